//! The aggregator's messages, as bytes ([`crate::wire`]):
//!
//! | key | from | to | content |
//! |---|---|---|---|
//! | `ies/<site>/offer` | site plant | aggregator | the site's regulation capacity c_i |
//! | `ies/<site>/split` | aggregator | site plant | the site's xi_i per minute of the day |
//! | `ies/<site>/report` | site plant | aggregator | the site's KPIs, delivered and instructed power per sample |

use crate::messages::{header, open, Kind};
use crate::wire::{Reader, WireError, Writer};

/// Values per message vector at most (a day of 5 s samples is 17 280).
const MAX_VALUES: usize = 1 << 16;

fn put_values(w: &mut Writer, v: &[f64]) {
    w.len(v.len());
    w.f64s(v);
}

fn get_values(r: &mut Reader<'_>, what: &'static str) -> Result<Vec<f64>, WireError> {
    let n = r.len(what, MAX_VALUES)?;
    (0..n).map(|_| r.f64(what)).collect()
}

/// A site's offer.
#[derive(Debug, Clone, PartialEq)]
pub struct OfferMsg {
    /// The site.
    pub site: u32,
    /// Its regulation capacity c_i (fraction of its baseline).
    pub capacity: f64,
}

impl OfferMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Offer, 0.0);
        w.u32(self.site);
        w.f64(self.capacity);
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, _) = open(bytes, Kind::Offer)?;
        let site = r.u32("site")?;
        let capacity = r.f64("capacity")?;
        if !(0.0..=1.0).contains(&capacity) {
            return Err(WireError::Invalid {
                what: "capacity",
                why: format!("{capacity} is not a fraction in [0, 1]"),
            });
        }
        r.finish()?;
        Ok(Self { site, capacity })
    }
}

/// The aggregator's split for one site.
#[derive(Debug, Clone, PartialEq)]
pub struct SplitMsg {
    /// The site.
    pub site: u32,
    /// Its regulation factor xi_i per minute of the day.
    pub xi: Vec<f64>,
}

impl SplitMsg {
    /// The bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = header(Kind::Split, 0.0);
        w.u32(self.site);
        put_values(&mut w, &self.xi);
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, _) = open(bytes, Kind::Split)?;
        let site = r.u32("site")?;
        let xi = get_values(&mut r, "xi")?;
        r.finish()?;
        Ok(Self { site, xi })
    }
}

/// A site's run, sent at its end.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportMsg {
    /// The site.
    pub site: u32,
    /// The site's final E_p, E_t, E_e, E_glb (paper eq. 14).
    pub kpis: [f64; 4],
    /// Delivered power y1 = P_sl per control sample after the first, kW.
    pub delivered: Vec<f64>,
    /// Instructed power (1 + xi_i) y_i^b at the same samples, kW.
    pub instructed: Vec<f64>,
}

impl ReportMsg {
    /// The bytes.
    pub fn encode(&self, t: f64) -> Vec<u8> {
        let mut w = header(Kind::Report, t);
        w.u32(self.site);
        w.f64s(&self.kpis);
        put_values(&mut w, &self.delivered);
        put_values(&mut w, &self.instructed);
        w.into_bytes()
    }

    /// Parses `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let (mut r, _) = open(bytes, Kind::Report)?;
        let site = r.u32("site")?;
        let kpis = r.f64_array::<4>("kpis")?;
        let delivered = get_values(&mut r, "delivered power")?;
        let instructed = get_values(&mut r, "instructed power")?;
        if delivered.len() != instructed.len() {
            return Err(WireError::Invalid {
                what: "instructed power",
                why: format!(
                    "{} values for {} delivered",
                    instructed.len(),
                    delivered.len()
                ),
            });
        }
        r.finish()?;
        Ok(Self {
            site,
            kpis,
            delivered,
            instructed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_reject_others() {
        let o = OfferMsg {
            site: 3,
            capacity: 0.25,
        };
        assert_eq!(OfferMsg::decode(&o.encode()).unwrap(), o);
        let s = SplitMsg {
            site: 1,
            xi: vec![0.1, -0.25, 0.0],
        };
        assert_eq!(SplitMsg::decode(&s.encode()).unwrap(), s);
        let r = ReportMsg {
            site: 2,
            kpis: [1.0, 2.0, -3.0, 4.0],
            delivered: vec![500.0, 510.5],
            instructed: vec![505.0, f64::MIN_POSITIVE],
        };
        assert_eq!(ReportMsg::decode(&r.encode(3600.0)).unwrap(), r);
        assert!(SplitMsg::decode(&o.encode()).is_err());
        assert!(OfferMsg::decode(
            &OfferMsg {
                site: 0,
                capacity: 1.5
            }
            .encode()
        )
        .is_err());
        let mut cut = r.encode(0.0);
        cut.pop();
        assert!(ReportMsg::decode(&cut).is_err());
    }
}
