//! `fmi2Get*` / `fmi2Set*` by value reference and `fmi2GetDirectionalDerivative`: lengths
//! checked, every string copied out before the next call.

use std::ffi::{c_char, c_int, CStr, CString};

use super::Instance;
use crate::error::{Error, Result};

impl Instance {
    fn check_lengths(references: usize, values: usize) -> Result<()> {
        if references == values {
            Ok(())
        } else {
            Err(Error::LengthMismatch { references, values })
        }
    }

    /// `fmi2GetReal` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        self.check("fmi2GetReal", raw).map(drop)
    }

    /// `fmi2SetReal`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetReal", raw).map(drop)
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = (∂unknowns/∂knowns) · dv_known` at the
    /// current point (FMI 2.0.5 section 2.1.9).
    ///
    /// # Errors
    /// [`Error::NotSupported`] without `providesDirectionalDerivative`,
    /// [`Error::MissingSymbol`], [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<()> {
        if !self
            .shared
            .model_description
            .co_simulation
            .provides_directional_derivative
        {
            return Err(Error::NotSupported {
                capability: "providesDirectionalDerivative",
            });
        }
        Self::check_lengths(knowns.len(), dv_known.len())?;
        Self::check_lengths(unknowns.len(), dv_unknown.len())?;
        self.guard(false)?;
        let f = self
            .shared
            .api
            .get_directional_derivative
            .ok_or(Error::MissingSymbol {
                symbol: "fmi2GetDirectionalDerivative",
            })?;
        self.log_env.clear();
        // SAFETY: each array holds as many elements as the count passed with it.
        let raw = unsafe {
            f(
                self.component,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        self.check("fmi2GetDirectionalDerivative", raw).map(drop)
    }

    /// `fmi2GetInteger` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        // SAFETY: both arrays hold `vrs.len()` elements; i32 is c_int here.
        let raw = unsafe {
            (self.shared.api.get_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", raw).map(drop)
    }

    /// `fmi2SetInteger`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        self.check("fmi2SetInteger", raw).map(drop)
    }

    /// `fmi2GetBoolean` into `values`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(true)?;
        let mut raw_values = vec![0 as c_int; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", raw)?;
        for (v, r) in values.iter_mut().zip(raw_values) {
            *v = r != 0;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::Call`].
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        let raw_values: Vec<c_int> = values.iter().map(|&b| c_int::from(b)).collect();
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.set_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", raw).map(drop)
    }

    /// `fmi2GetString`; the strings are copied out (the FMU's buffers are only valid until the
    /// next call).
    ///
    /// # Errors
    /// [`Error::Call`].
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        self.guard(true)?;
        let mut ptrs: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let raw = unsafe {
            (self.shared.api.get_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
        };
        self.check("fmi2GetString", raw)?;
        Ok(ptrs
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// `fmi2SetString`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`], [`Error::InvalidValue`] (interior NUL), [`Error::Call`].
    pub fn set_string<S: AsRef<str>>(&mut self, vrs: &[u32], values: &[S]) -> Result<()> {
        Self::check_lengths(vrs.len(), values.len())?;
        self.guard(false)?;
        self.log_env.clear();
        self.string_buf.clear();
        for s in values {
            let c = CString::new(s.as_ref()).map_err(|_| {
                Error::InvalidValue(format!("string {:?} contains NUL", s.as_ref()))
            })?;
            self.string_buf.push(c);
        }
        let ptrs: Vec<*const c_char> = self.string_buf.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements of valid C strings.
        let raw = unsafe {
            (self.shared.api.set_string)(self.component, vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        };
        self.check("fmi2SetString", raw).map(drop)
    }
}
