//! Floats that survive JSON: `serde_json` writes NaN (an empty mean, a rate before its first
//! record) as `null` and cannot read `null` back as an `f64`. Fields marked
//! `#[serde(with = "json_float")]` write NaN as `null` and read `null` as NaN; every finite value
//! round-trips bit for bit (the crate's `float_roundtrip`).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A value made of floats, with a JSON form that can hold NaN.
pub trait JsonFloat: Sized {
    /// The form written: each float an `Option<f64>`, `None` for NaN.
    type Repr: Serialize + DeserializeOwned;
    /// The form written.
    fn to_repr(&self) -> Self::Repr;
    /// The value read back; `None` if the form has the wrong shape (an array's length).
    fn from_repr(r: Self::Repr) -> Option<Self>;
}

impl JsonFloat for f64 {
    type Repr = Option<f64>;
    fn to_repr(&self) -> Option<f64> {
        (!self.is_nan()).then_some(*self)
    }
    fn from_repr(r: Option<f64>) -> Option<Self> {
        Some(r.unwrap_or(f64::NAN))
    }
}

impl<T: JsonFloat> JsonFloat for Vec<T> {
    type Repr = Vec<T::Repr>;
    fn to_repr(&self) -> Self::Repr {
        self.iter().map(T::to_repr).collect()
    }
    fn from_repr(r: Self::Repr) -> Option<Self> {
        r.into_iter().map(T::from_repr).collect()
    }
}

impl<T: JsonFloat, const N: usize> JsonFloat for [T; N] {
    type Repr = Vec<T::Repr>;
    fn to_repr(&self) -> Self::Repr {
        self.iter().map(T::to_repr).collect()
    }
    fn from_repr(r: Self::Repr) -> Option<Self> {
        let v: Vec<T> = r.into_iter().map(T::from_repr).collect::<Option<_>>()?;
        v.try_into().ok()
    }
}

impl<A: JsonFloat, B: JsonFloat> JsonFloat for (A, B) {
    type Repr = (A::Repr, B::Repr);
    fn to_repr(&self) -> Self::Repr {
        (self.0.to_repr(), self.1.to_repr())
    }
    fn from_repr(r: Self::Repr) -> Option<Self> {
        Some((A::from_repr(r.0)?, B::from_repr(r.1)?))
    }
}

/// Writes `v` with NaN as `null`.
pub fn serialize<T: JsonFloat, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    v.to_repr().serialize(s)
}

/// Reads a value written by [`serialize`].
pub fn deserialize<'de, T: JsonFloat, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    let r = T::Repr::deserialize(d)?;
    T::from_repr(r).ok_or_else(|| serde::de::Error::custom("an array of the wrong length"))
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, Debug)]
    struct S {
        #[serde(with = "super")]
        x: f64,
        #[serde(with = "super")]
        v: Vec<f64>,
        #[serde(with = "super")]
        pairs: Vec<(f64, [f64; 2])>,
    }

    #[test]
    fn nan_and_finite_values_round_trip_bit_for_bit() {
        let s = S {
            x: f64::NAN,
            v: vec![f64::NAN, 0.1 + 0.2, -1e-300, f64::MAX],
            pairs: vec![(0.4, [1.0 / 3.0, f64::NAN])],
        };
        let text = serde_json::to_string(&s).unwrap();
        assert!(text.contains("null"), "{text}");
        let back: S = serde_json::from_str(&text).unwrap();
        assert!(back.x.is_nan());
        assert!(back.v[0].is_nan());
        for (a, b) in s.v[1..].iter().zip(&back.v[1..]) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(back.pairs[0].1[0].to_bits(), (1.0f64 / 3.0).to_bits());
        assert!(back.pairs[0].1[1].is_nan());
    }

    #[test]
    fn an_array_of_the_wrong_length_is_an_error() {
        let e = serde_json::from_str::<S>(r#"{"x":1,"v":[],"pairs":[[0.4,[1.0]]]}"#).unwrap_err();
        assert!(e.to_string().contains("wrong length"), "{e}");
    }
}
