//! `documentation/index.html`: the variables, units, bad-input policy and capabilities.

use std::fmt::Write as _;

use super::{real, Build, Interface};
use crate::instance::DEFAULT_RTOL;
use crate::variables::{Causality, RangePolicy, Role, Start};

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes `documentation/index.html`: variables, units, the bad-input policy, capabilities.
#[must_use]
pub fn documentation_html(iface: &Interface) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ies.fmu</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:auto}} td,th{{border:1px solid #ccc;padding:2px 6px}} table{{border-collapse:collapse}}</style>
</head><body>
<h1>ies.fmu: integrated energy system plant (FMI 2.0, Co-Simulation and Model Exchange)</h1>
<p>GUID <code>{guid}</code>. The plant is the 23-state model of the project's plant specification
(plant-model crate), after Wu, Yin, Pan and Liu, <i>Distributed economic predictive control of
integrated energy systems</i>: dx/dt = f(x, u, z, w), y = h(x, u, z, w) (paper eq. 1).
Start values are the Newton-solved nominal equilibrium of the calibrated parameters (paper Table 1).</p>

<h2>Capabilities</h2>
<ul>
<li>Co-Simulation (main interface) and Model Exchange in one binary, <code>binaries/linux64/ies.so</code>.</li>
<li><code>fmi2DoStep</code> integrates with an adaptive Dormand&ndash;Prince 5(4) method (plant_model::Integrator),
relative tolerance {rtol:e} unless <code>fmi2SetupExperiment</code> defines one; the plant's time constants range
from 0.8 s to 18000 s. Inputs are held constant over a step (zero-order hold); changes of z act from the
communication point at which they are set.</li>
<li><code>canHandleVariableCommunicationStepSize</code>, <code>canGetAndSetFMUstate</code>,
<code>canSerializeFMUstate</code> (the state includes time, inputs, parameters and the integrator's step-size memory),
<code>providesDirectionalDerivative</code> (exact, forward-mode automatic differentiation of the model).</li>
<li>Any number of instances per process, in any threads (no global state); <code>fmi2Reset</code>.</li>
<li>No event indicators; <code>canInterpolateInputs=false</code>, <code>maxOutputDerivativeOrder=0</code>,
no asynchronous steps (<code>fmi2CancelStep</code> always returns fmi2Error).</li>
</ul>

<h2>Bad-input policy</h2>
<ul>
<li>NaN or infinite value for any variable, seed or time: <b>fmi2Error</b>, value rejected.</li>
<li>Continuous inputs u outside [min, max] of the table below: <b>clamped</b> to the bound,
<b>fmi2Warning</b> naming the variable; an excess within 1e-9 &middot; (1 + |bound|) of the bound (rounding) is
taken as the bound with fmi2OK. The accepted range of u is the hull of 0 (unit off) and the operating range
z&middot;[u_min, u_max]; staying within the operating range is the controller's job.</li>
<li>Disturbances w (t_a, S_ra, P_d, Q_o) outside their physical range [min, max]: <b>fmi2Error</b>, value
rejected (bad data, never clamped; the same rounding allowance).</li>
<li>States have a physical range [min, max] (beyond any climate or circuit the model represents). Set outside it:
<b>fmi2Error</b>. A step whose end state lies outside it (beyond a slack of {slack:e} times the state's typical
magnitude): <b>fmi2Discard</b> naming the state, and the state stays at the communication point.</li>
<li>Integer inputs z other than 0 or 1: <b>fmi2Error</b>, value rejected.</li>
<li>Calculated outputs (P_sl and the unit quantities P_pv .. P_bar_eff) declare the physical range [min, max] of
their unit at the default parameters (what the unit can give with its inputs and disturbances in their physical
ranges). They are functions of the checked states and inputs and are not checked again: a value outside it is
returned as computed (a changed parameter, such as more PV modules, moves the range).</li>
<li>The time derivatives der(x) (locals) declare no range: how fast a state may change has no physical bound of its
own; what a step may reach is bounded by the states' ranges above.</li>
<li>States (settable before <code>fmi2ExitInitializationMode</code>; in Model Exchange also in event and
continuous-time mode, like <code>fmi2SetContinuousStates</code>) and parameters (fixed: settable before
<code>fmi2ExitInitializationMode</code> only, each in its physical domain: the table's [min, max], positive where
min is 0, whole numbers for counts, fractions at most 1): otherwise <b>fmi2Error</b>, value rejected.
The initial point must satisfy 0 &lt; C_sot &lt; 1 (checked at <code>fmi2ExitInitializationMode</code>).</li>
<li>Unknown value references, a value reference of the wrong type, setting a calculated variable: <b>fmi2Error</b>.</li>
<li>A call not allowed in the current state (FMI 2.0 state machine, as in the Reference FMUs), a function of the
other interface, NULL pointers, wrong array lengths: <b>fmi2Error</b> with "illegal call sequence" or the reason.</li>
<li><code>fmi2Instantiate</code> with an empty name, an unknown fmuType or a GUID other than the one above: NULL, logged.</li>
<li><code>fmi2DoStep</code> whose currentCommunicationPoint differs from the FMU's time by more than
1e-9&middot;max(1, |t|), a step size that is not positive or longer than {max_h} s, or a step past stopTime:
<b>fmi2Error</b>. If the integrator cannot complete a step (the state leaves the model's domain, the step size falls
below its minimum or stops advancing the time, more than {max_steps} integrator steps), <b>fmi2Discard</b> with the
cause and the state stays at the communication point (<code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> tells
where).</li>
<li>An FMU state restored by <code>fmi2SetFMUstate</code> or <code>fmi2DeSerializeFMUstate</code> passes the same
checks as the live calls (inputs and disturbances within [min, max], states within their physical range, z in {{0, 1}},
tolerance in (0, 1), ordered finite times, parameters in their physical domains); the serialized form stores no
integrator settings: tolerances and step limits are re-derived from the tolerance and the parameters. Otherwise
<b>fmi2Error</b> naming the field.</li>
<li>An FMU state belongs to the instance that created it (another instance's, a freed or a foreign pointer:
<b>fmi2Error</b>, never dereferenced); move states between instances in serialized form. States not freed by the
importer are freed by <code>fmi2FreeInstance</code>.</li>
<li>After fmi2Error the instance only accepts getters, <code>fmi2SetFMUstate</code> (roll back),
<code>fmi2Reset</code> and <code>fmi2FreeInstance</code>. An internal panic is caught at the boundary and reported as
fmi2Error; other instances are unaffected.</li>
<li>All messages go through the logger callback (never stdout/stderr); <code>%</code> is sent as <code>%%</code> because
importers treat the message as a printf format.</li>
</ul>

<h2>Variables</h2>
<p>Note: <code>t_br</code> (vr 122) is both the state x23 and the controlled output y2; it is exposed once.</p>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>unit</th><th>min</th><th>max</th><th>start</th><th>out-of-range policy</th><th>description</th></tr>
"#,
        guid = iface.guid,
        rtol = DEFAULT_RTOL,
        slack = crate::state_check::STATE_SLACK,
        max_h = crate::instance::MAX_COMMUNICATION_STEP,
        max_steps = plant_model::integrate::MAX_STEPS_PER_CALL,
    );
    for v in &iface.table {
        let bound = |x: f64| {
            if x.is_finite() {
                real(x)
            } else {
                String::new()
            }
        };
        let start = match v.start {
            Some(Start::Real(s)) => real(s),
            Some(Start::Integer(s)) => s.to_string(),
            None => String::new(),
        };
        let policy = match (v.causality, v.range_policy) {
            (Causality::Output | Causality::Local, _) if !matches!(v.role, Role::State(_)) => {
                "not settable"
            }
            (_, RangePolicy::Clamp) => "clamp, fmi2Warning",
            (_, RangePolicy::Reject) => "reject, fmi2Error",
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            html_escape(&v.name),
            v.vr,
            v.causality.as_str(),
            v.variability.as_str(),
            v.unit.unwrap_or("1"),
            bound(v.min),
            bound(v.max),
            start,
            policy,
            html_escape(&v.description)
        );
    }
    h.push_str("</table>\n");
    if iface.build == Build::FaultInjection {
        let _ = write!(
            h,
            "<h2>Fault injection (this test build only)</h2>\n<p>At <code>fmi2Instantiate</code> this binary reads the \
environment variable <code>{env}</code>: <code>discard@T</code> (the step passing t = T s returns fmi2Discard), \
<code>error@T</code> (fmi2Error), <code>nan@T</code> (from t = T s P_sl reads NaN with fmi2OK), <code>stall@T[:S]</code> \
(that step sleeps S s, default {stall} s, once), <code>panic@T</code> (that step panics; reported as fmi2Error). \
Unset or empty: no fault. Anything else: fmi2Instantiate fails. <code>ies.fmu</code> never reads it.</p>\n",
            env = crate::fault::ENV,
            stall = crate::fault::DEFAULT_STALL_S,
        );
    }
    h.push_str("</body></html>\n");
    h
}
