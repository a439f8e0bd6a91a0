/*
 * The FMI 2.0 logger callback (fmi2CallbackLogger) is C-variadic: the FMU passes a printf-style
 * format and its arguments. Stable Rust cannot define such a function, so this shim formats the
 * message with vsnprintf and hands the finished text to a non-variadic sink written in Rust.
 *
 * The componentEnvironment pointer the importer gives to fmi2Instantiate points to a struct whose
 * first member is that sink (see `LogEnv` in src/logging.rs, which is #[repr(C)]).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi_import_sink)(void *env, const char *instance_name, int status,
                                const char *category, const char *message);

typedef struct {
    fmi_import_sink sink;
} fmi_import_env;

void fmi_import_logger(void *env, const char *instance_name, int status, const char *category,
                       const char *message, ...) {
    char small[1024];
    char *text = small;
    char *heap = NULL;
    va_list args;
    int needed;

    if (env == NULL || ((fmi_import_env *)env)->sink == NULL) {
        return;
    }
    if (message == NULL) {
        ((fmi_import_env *)env)->sink(env, instance_name, status, category, "");
        return;
    }

    va_start(args, message);
    needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);

    if (needed < 0) {
        /* An encoding error in the FMU's format: pass the raw format string. */
        text = (char *)message;
    } else if ((size_t)needed >= sizeof small) {
        heap = (char *)malloc((size_t)needed + 1);
        if (heap != NULL) {
            va_start(args, message);
            vsnprintf(heap, (size_t)needed + 1, message, args);
            va_end(args);
            text = heap;
        }
        /* Without memory the truncated text in `small` is still delivered. */
    }

    ((fmi_import_env *)env)->sink(env, instance_name, status, category, text);
    free(heap);
}
