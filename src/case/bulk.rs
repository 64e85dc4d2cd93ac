//! The soil's bulk modulus as the case gives it (`soil.bulk_modulus`): a name or a value.

use serde::Deserialize;

/// Bulk modulus choice for the soil Hooke pressure (eq. 19): "paper" (K = 50 rho0 g Hmax),
/// "elastic" (K = E / (3 (1 - 2 nu))) or an explicit value in Pa.
#[derive(Debug, Clone)]
pub enum BulkModulus {
    Named(String),
    Value(f64),
}

/// A string or a number (integer or float). Hand-written rather than `#[serde(untagged)]` so
/// that a wrong type reports what is allowed instead of "did not match any variant"; the
/// string itself is checked by `validate`.
impl<'de> Deserialize<'de> for BulkModulus {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = BulkModulus;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"paper\", \"elastic\" or a bulk modulus in Pa (a number > 0)")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<BulkModulus, E> {
                Ok(BulkModulus::Named(v.to_string()))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<BulkModulus, E> {
                Ok(BulkModulus::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<BulkModulus, E> {
                Ok(BulkModulus::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<BulkModulus, E> {
                Ok(BulkModulus::Value(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}
