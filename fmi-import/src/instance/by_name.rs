//! One variable at a time by name (the model description gives its value reference and type).

use super::Instance;
use crate::error::{Error, Result};
use crate::model_description::{Value, VarType};

impl Instance {
    fn vr(&self, name: &str, ty: VarType) -> Result<u32> {
        self.shared.model_description.value_reference(name, ty)
    }

    /// Reads one Real variable by name.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn get_real_by_name(&mut self, name: &str) -> Result<f64> {
        let vr = self.vr(name, VarType::Real)?;
        let mut v = [0.0];
        self.get_real(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Real variable by name.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn set_real_by_name(&mut self, name: &str, value: f64) -> Result<()> {
        let vr = self.vr(name, VarType::Real)?;
        self.set_real(&[vr], &[value])
    }

    /// Reads one Integer variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_integer_by_name(&mut self, name: &str) -> Result<i32> {
        let vr = self.vr(name, VarType::Integer)?;
        let mut v = [0];
        self.get_integer(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Integer variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`].
    pub fn set_integer_by_name(&mut self, name: &str, value: i32) -> Result<()> {
        let vr = self.vr(name, VarType::Integer)?;
        self.set_integer(&[vr], &[value])
    }

    /// Reads one Boolean variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_boolean_by_name(&mut self, name: &str) -> Result<bool> {
        let vr = self.vr(name, VarType::Boolean)?;
        let mut v = [false];
        self.get_boolean(&[vr], &mut v)?;
        Ok(v[0])
    }

    /// Writes one Boolean variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`].
    pub fn set_boolean_by_name(&mut self, name: &str, value: bool) -> Result<()> {
        let vr = self.vr(name, VarType::Boolean)?;
        self.set_boolean(&[vr], &[value])
    }

    /// Reads one String variable by name.
    ///
    /// # Errors
    /// As [`Instance::get_real_by_name`].
    pub fn get_string_by_name(&mut self, name: &str) -> Result<String> {
        let vr = self.vr(name, VarType::String)?;
        let mut v = self.get_string(&[vr])?;
        v.pop()
            .ok_or_else(|| Error::InvalidValue("fmi2GetString returned no value".into()))
    }

    /// Writes one String variable by name.
    ///
    /// # Errors
    /// As [`Instance::set_real_by_name`], and [`Error::InvalidValue`].
    pub fn set_string_by_name(&mut self, name: &str, value: &str) -> Result<()> {
        let vr = self.vr(name, VarType::String)?;
        self.set_string(&[vr], &[value])
    }

    /// Reads any variable by name, typed by the model description.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::Call`].
    pub fn get(&mut self, name: &str) -> Result<Value> {
        let ty = self.shared.model_description.variable(name)?.var_type();
        Ok(match ty {
            VarType::Real => Value::Real(self.get_real_by_name(name)?),
            VarType::Integer => Value::Integer(self.get_integer_by_name(name)?),
            VarType::Boolean => Value::Boolean(self.get_boolean_by_name(name)?),
            VarType::String => Value::String(self.get_string_by_name(name)?),
        })
    }

    /// Writes any variable by name; the value's type must match the variable's.
    ///
    /// # Errors
    /// [`Error::UnknownVariable`], [`Error::TypeMismatch`], [`Error::Call`].
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        match value {
            Value::Real(v) => self.set_real_by_name(name, *v),
            Value::Integer(v) => self.set_integer_by_name(name, *v),
            Value::Boolean(v) => self.set_boolean_by_name(name, *v),
            Value::String(v) => self.set_string_by_name(name, v),
        }
    }
}
