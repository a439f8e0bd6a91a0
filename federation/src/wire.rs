//! The bytes of the federation's messages: little-endian fixed-width numbers (an f64 travels as
//! its 8 bytes, so what arrives is bit for bit what was sent), lengths before sequences, and a
//! reader whose every failure says what was malformed.

/// A malformed message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// The message ended inside a field.
    #[error("truncated at byte {at} reading {what}")]
    Truncated {
        /// The field.
        what: &'static str,
        /// Offset.
        at: usize,
    },
    /// A field has an impossible value.
    #[error("{what}: {why}")]
    Invalid {
        /// The field.
        what: &'static str,
        /// Why.
        why: String,
    },
    /// Bytes after the last field.
    #[error("{0} unexpected bytes after the message")]
    Trailing(usize),
}

/// Builds a message.
#[derive(Debug, Default)]
pub struct Writer(Vec<u8>);

impl Writer {
    /// The bytes written.
    pub fn into_bytes(self) -> Vec<u8> {
        self.0
    }

    /// Appends raw bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.0.extend_from_slice(b);
    }

    /// Appends a u32.
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// Appends an i32.
    pub fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// Appends an f64 (its bits).
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// Appends a bool as one byte.
    pub fn bool(&mut self, v: bool) {
        self.0.push(u8::from(v));
    }

    /// Appends a length (u32).
    pub fn len(&mut self, n: usize) {
        // Messages are far below 4 GiB (a plan is a few hundred numbers).
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// Appends f64 values without their count (fixed-size arrays).
    pub fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }

    /// Appends a count and rows of f64 (each row with its own count).
    pub fn rows(&mut self, rows: &[Vec<f64>]) {
        self.len(rows.len());
        for r in rows {
            self.len(r.len());
            self.f64s(r);
        }
    }

    /// Appends a UTF-8 string with its length.
    pub fn str(&mut self, s: &str) {
        self.len(s.len());
        self.bytes(s.as_bytes());
    }
}

/// Reads a message.
#[derive(Debug)]
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

/// Longest sequence a message may announce (guards against garbage lengths).
const MAX_LEN: usize = 1 << 16;

impl<'a> Reader<'a> {
    /// Reads `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// The next `n` bytes.
    pub fn take(&mut self, what: &'static str, n: usize) -> Result<&'a [u8], WireError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or(WireError::Truncated { what, at: self.at })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], WireError> {
        let s = self.take(what, N)?;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// A u32.
    pub fn u32(&mut self, what: &'static str) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    /// An i32.
    pub fn i32(&mut self, what: &'static str) -> Result<i32, WireError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }

    /// An f64.
    pub fn f64(&mut self, what: &'static str) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    /// A bool (0 or 1).
    pub fn bool(&mut self, what: &'static str) -> Result<bool, WireError> {
        match self.array::<1>(what)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(WireError::Invalid {
                what,
                why: format!("byte {b} is not a bool"),
            }),
        }
    }

    /// A length, at most `max`.
    pub fn len(&mut self, what: &'static str, max: usize) -> Result<usize, WireError> {
        let n = self.u32(what)? as usize;
        if n > max.min(MAX_LEN) {
            return Err(WireError::Invalid {
                what,
                why: format!("length {n} above {}", max.min(MAX_LEN)),
            });
        }
        Ok(n)
    }

    /// `N` f64 values.
    pub fn f64_array<const N: usize>(&mut self, what: &'static str) -> Result<[f64; N], WireError> {
        let mut a = [0.0; N];
        for v in &mut a {
            *v = self.f64(what)?;
        }
        Ok(a)
    }

    /// Rows of f64: exactly `rows` rows of exactly `cols` values.
    pub fn rows(
        &mut self,
        what: &'static str,
        rows: usize,
        cols: usize,
    ) -> Result<Vec<Vec<f64>>, WireError> {
        let n = self.len(what, MAX_LEN)?;
        if n != rows {
            return Err(WireError::Invalid {
                what,
                why: format!("{n} rows, expected {rows}"),
            });
        }
        (0..n)
            .map(|_| {
                let m = self.len(what, MAX_LEN)?;
                if m != cols {
                    return Err(WireError::Invalid {
                        what,
                        why: format!("a row of {m} values, expected {cols}"),
                    });
                }
                (0..m).map(|_| self.f64(what)).collect()
            })
            .collect()
    }

    /// Rows of f64 of any shape (at most `max` rows).
    pub fn any_rows(&mut self, what: &'static str, max: usize) -> Result<Vec<Vec<f64>>, WireError> {
        let n = self.len(what, max)?;
        (0..n)
            .map(|_| {
                let m = self.len(what, MAX_LEN)?;
                (0..m).map(|_| self.f64(what)).collect()
            })
            .collect()
    }

    /// A UTF-8 string of at most `max` bytes.
    pub fn str(&mut self, what: &'static str, max: usize) -> Result<String, WireError> {
        let n = self.len(what, max)?;
        let b = self.take(what, n)?;
        String::from_utf8(b.to_vec()).map_err(|e| WireError::Invalid {
            what,
            why: e.to_string(),
        })
    }

    /// Ends the message: no bytes may be left.
    pub fn finish(self) -> Result<(), WireError> {
        match self.bytes.len() - self.at {
            0 => Ok(()),
            n => Err(WireError::Trailing(n)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_bit_for_bit() {
        let mut w = Writer::default();
        let odd = [f64::from_bits(1), -0.0, f64::NAN, 1.0 / 3.0, f64::MAX];
        w.f64s(&odd);
        w.rows(&[vec![1.5, 2.5], vec![3.5, 4.5]]);
        w.str("fast1");
        w.bool(true);
        w.i32(-7);
        let bytes = w.into_bytes();
        let mut r = Reader::new(&bytes);
        let back: [f64; 5] = r.f64_array("odd").unwrap();
        for (a, b) in odd.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(r.rows("rows", 2, 2).unwrap()[1], vec![3.5, 4.5]);
        assert_eq!(r.str("name", 64).unwrap(), "fast1");
        assert!(r.bool("flag").unwrap());
        assert_eq!(r.i32("int").unwrap(), -7);
        r.finish().unwrap();
    }

    #[test]
    fn malformed_bytes_are_typed_errors() {
        let mut w = Writer::default();
        w.rows(&[vec![1.0, 2.0]]);
        let bytes = w.into_bytes();
        assert!(matches!(
            Reader::new(&bytes).rows("plan", 2, 2),
            Err(WireError::Invalid { .. })
        ));
        assert!(matches!(
            Reader::new(&bytes[..bytes.len() - 1]).rows("plan", 1, 2),
            Err(WireError::Truncated { .. })
        ));
        let mut r = Reader::new(&bytes);
        r.u32("count").unwrap();
        assert!(matches!(r.finish(), Err(WireError::Trailing(20))));
        assert!(matches!(
            Reader::new(&[7]).bool("flag"),
            Err(WireError::Invalid { .. })
        ));
        assert!(matches!(
            Reader::new(&u32::MAX.to_le_bytes()).str("name", 64),
            Err(WireError::Invalid { .. })
        ));
    }
}
