//! Stage keys: blake3 of the stage name, its code version, the stage's whole input value
//! (see [`super::input`]) and the keys of its input stages. Equal keys mean equal outputs.
//!
//! The input value is hashed through [`CanonicalHasher`], a serde serializer that feeds
//! the hasher a tagged, length-prefixed byte stream instead of text: no float formatting,
//! no map-order dependence, and numbers canonicalised so that `-0.0` and `0.0` make one key
//! and every NaN one other key (JSON would write NaN as `null`, colliding with `None`).

use serde::Serialize;
use serde::ser;

/// Version of the cache entry layout (artifact names, scalar encoding, key encoding) shared
/// by all stages; bumping it invalidates every entry at once.
pub const CACHE_FORMAT: u32 = 3;

/// A 32-byte blake3 stage key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StageKey([u8; 32]);

impl StageKey {
    /// The key of a stage `name` at code `version` that receives `input` and reads the
    /// outputs of the stages keyed `inputs`.
    pub fn of<T: Serialize + ?Sized>(
        name: &str,
        version: u32,
        input: &T,
        inputs: &[StageKey],
    ) -> StageKey {
        let mut h = CanonicalHasher::new();
        h.bytes(b"percolate-stage");
        h.u64(CACHE_FORMAT as u64);
        h.bytes(name.as_bytes());
        h.u64(version as u64);
        input
            .serialize(&mut h)
            .expect("stage inputs are plain data and always serialise");
        h.u64(inputs.len() as u64);
        for key in inputs {
            h.raw(&key.0);
        }
        StageKey(*h.hasher.finalize().as_bytes())
    }

    pub fn hex(&self) -> String {
        blake3::Hash::from_bytes(self.0).to_hex().to_string()
    }

    /// First 12 hex digits, for terminal output.
    pub fn short(&self) -> String {
        self.hex()[..12].to_string()
    }
}

/// The canonical bits of a float in a key: `-0.0` → `0.0`, every NaN → one quiet NaN.
pub fn canonical_bits(x: f64) -> u64 {
    if x == 0.0 {
        0
    } else if x.is_nan() {
        0x7ff8_0000_0000_0000
    } else {
        x.to_bits()
    }
}

/// A serde serializer that hashes: every value is a type tag followed by its content, and
/// every variable-length part (strings, bytes, sequences, maps) is length-prefixed, so two
/// different values cannot produce the same stream.
pub struct CanonicalHasher {
    hasher: blake3::Hasher,
}

#[derive(Debug)]
pub struct KeyError(String);

impl std::fmt::Display for KeyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for KeyError {}
impl ser::Error for KeyError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        KeyError(msg.to_string())
    }
}

mod tag {
    pub const BOOL: u8 = 1;
    pub const INT: u8 = 2;
    pub const UINT: u8 = 3;
    pub const FLOAT: u8 = 4;
    pub const STR: u8 = 5;
    pub const BYTES: u8 = 6;
    pub const NONE: u8 = 7;
    pub const SOME: u8 = 8;
    pub const UNIT: u8 = 9;
    pub const VARIANT: u8 = 10;
    pub const SEQ: u8 = 11;
    pub const MAP: u8 = 12;
    pub const STRUCT: u8 = 13;
    pub const FIELD: u8 = 14;
}

impl CanonicalHasher {
    fn new() -> Self {
        CanonicalHasher {
            hasher: blake3::Hasher::new(),
        }
    }
    fn raw(&mut self, bytes: &[u8]) {
        self.hasher.update(bytes);
    }
    fn u64(&mut self, x: u64) {
        self.hasher.update(&x.to_le_bytes());
    }
    fn bytes(&mut self, bytes: &[u8]) {
        self.u64(bytes.len() as u64);
        self.hasher.update(bytes);
    }
    fn tag(&mut self, t: u8) {
        self.hasher.update(&[t]);
    }
    fn variant(&mut self, index: u32, name: &str) {
        self.tag(tag::VARIANT);
        self.u64(index as u64);
        self.bytes(name.as_bytes());
    }
}

/// Sequences, maps and structs: each element is self-delimiting (tagged), and the length
/// is written up front when known or as an end marker otherwise.
pub struct Compound<'a> {
    h: &'a mut CanonicalHasher,
    counted: bool,
}

impl Compound<'_> {
    fn end(self) {
        if !self.counted {
            // Unknown length: a terminator that no element starts with.
            self.h.tag(0xff);
        }
    }
}

impl<'a> ser::Serializer for &'a mut CanonicalHasher {
    type Ok = ();
    type Error = KeyError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, v: bool) -> Result<(), KeyError> {
        self.tag(tag::BOOL);
        self.raw(&[v as u8]);
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> Result<(), KeyError> {
        self.serialize_i64(v as i64)
    }
    fn serialize_i16(self, v: i16) -> Result<(), KeyError> {
        self.serialize_i64(v as i64)
    }
    fn serialize_i32(self, v: i32) -> Result<(), KeyError> {
        self.serialize_i64(v as i64)
    }
    fn serialize_i64(self, v: i64) -> Result<(), KeyError> {
        self.tag(tag::INT);
        self.raw(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> Result<(), KeyError> {
        self.serialize_u64(v as u64)
    }
    fn serialize_u16(self, v: u16) -> Result<(), KeyError> {
        self.serialize_u64(v as u64)
    }
    fn serialize_u32(self, v: u32) -> Result<(), KeyError> {
        self.serialize_u64(v as u64)
    }
    fn serialize_u64(self, v: u64) -> Result<(), KeyError> {
        self.tag(tag::UINT);
        self.u64(v);
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), KeyError> {
        self.serialize_f64(v as f64)
    }
    fn serialize_f64(self, v: f64) -> Result<(), KeyError> {
        self.tag(tag::FLOAT);
        self.u64(canonical_bits(v));
        Ok(())
    }
    fn serialize_char(self, v: char) -> Result<(), KeyError> {
        self.serialize_str(v.encode_utf8(&mut [0; 4]))
    }
    fn serialize_str(self, v: &str) -> Result<(), KeyError> {
        self.tag(tag::STR);
        self.bytes(v.as_bytes());
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), KeyError> {
        self.tag(tag::BYTES);
        self.bytes(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), KeyError> {
        self.tag(tag::NONE);
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), KeyError> {
        self.tag(tag::SOME);
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), KeyError> {
        self.tag(tag::UNIT);
        Ok(())
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Result<(), KeyError> {
        self.serialize_unit()
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> Result<(), KeyError> {
        self.variant(index, variant);
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        value: &T,
    ) -> Result<(), KeyError> {
        // Where an input came from, not what it is (a bed file's path; its content hash is
        // keyed beside it): one tag, so that the same bytes give the same key anywhere.
        if name == crate::scene::NOT_KEYED {
            self.tag(tag::UNIT);
            return Ok(());
        }
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        index: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), KeyError> {
        self.variant(index, variant);
        value.serialize(self)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Compound<'a>, KeyError> {
        self.tag(tag::SEQ);
        self.compound(len)
    }
    fn serialize_tuple(self, len: usize) -> Result<Compound<'a>, KeyError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, KeyError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, KeyError> {
        self.variant(index, variant);
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Compound<'a>, KeyError> {
        self.tag(tag::MAP);
        self.compound(len)
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<Compound<'a>, KeyError> {
        self.tag(tag::STRUCT);
        self.bytes(name.as_bytes());
        self.compound(Some(len))
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, KeyError> {
        self.variant(index, variant);
        self.serialize_struct(name, len)
    }
}

impl<'a> CanonicalHasher {
    fn compound(&'a mut self, len: Option<usize>) -> Result<Compound<'a>, KeyError> {
        match len {
            Some(n) => {
                self.u64(n as u64);
                Ok(Compound {
                    h: self,
                    counted: true,
                })
            }
            None => Ok(Compound {
                h: self,
                counted: false,
            }),
        }
    }
}

macro_rules! elements {
    ($($trait:ident :: $method:ident),*) => {$(
        impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = KeyError;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), KeyError> {
                value.serialize(&mut *self.h)
            }
            fn end(self) -> Result<(), KeyError> {
                Compound::end(self);
                Ok(())
            }
        }
    )*};
}
elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = KeyError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), KeyError> {
        key.serialize(&mut *self.h)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), KeyError> {
        value.serialize(&mut *self.h)
    }
    fn end(self) -> Result<(), KeyError> {
        Compound::end(self);
        Ok(())
    }
}

macro_rules! fields {
    ($($trait:ident),*) => {$(
        impl ser::$trait for Compound<'_> {
            type Ok = ();
            type Error = KeyError;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), KeyError> {
                self.h.tag(tag::FIELD);
                self.h.bytes(key.as_bytes());
                value.serialize(&mut *self.h)
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), KeyError> {
                // A skipped field still marks its place, so skipping one field and
                // serialising another cannot look alike.
                self.h.tag(tag::NONE);
                self.h.bytes(key.as_bytes());
                Ok(())
            }
            fn end(self) -> Result<(), KeyError> {
                Compound::end(self);
                Ok(())
            }
        }
    )*};
}
fields!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Part {
        v: Vec<f64>,
        name: String,
        opt: Option<f64>,
    }

    fn key(v: Vec<f64>, name: &str, opt: Option<f64>, inputs: &[StageKey]) -> StageKey {
        StageKey::of(
            "collision",
            1,
            &Part {
                v,
                name: name.into(),
                opt,
            },
            inputs,
        )
    }

    #[test]
    fn every_part_changes_the_key() {
        let base = key(vec![1.0, 2.0], "a", None, &[]);
        assert_eq!(base, key(vec![1.0, 2.0], "a", None, &[]));
        assert_ne!(base, key(vec![1.0, 2.5], "a", None, &[]));
        assert_ne!(base, key(vec![1.0, 2.0], "b", None, &[]));
        assert_ne!(base, key(vec![1.0, 2.0], "a", Some(0.0), &[]));
        assert_ne!(base, key(vec![1.0, 2.0], "a", None, &[base]));
        assert_ne!(base, StageKey::of("collision", 2, &(), &[]));
        // Moving a boundary between list elements changes the key.
        assert_ne!(
            key(vec![1.0, 2.0], "a", None, &[]),
            key(vec![1.0], "a", None, &[])
        );
        assert_ne!(
            StageKey::of("s", 1, &("ab", "c"), &[]),
            StageKey::of("s", 1, &("a", "bc"), &[])
        );
    }

    #[test]
    fn numbers_are_canonical() {
        // −0.0 and 0.0 are one value; NaN is one value, distinct from None and from 0.
        assert_eq!(
            key(vec![0.0], "a", None, &[]),
            key(vec![-0.0], "a", None, &[])
        );
        let nan_a = f64::NAN;
        let nan_b = f64::from_bits(0x7ff8_0000_0000_1234);
        assert!(nan_b.is_nan());
        assert_eq!(
            key(vec![nan_a], "a", None, &[]),
            key(vec![nan_b], "a", None, &[])
        );
        assert_ne!(
            key(vec![1.0], "a", Some(f64::NAN), &[]),
            key(vec![1.0], "a", None, &[])
        );
        assert_ne!(
            key(vec![f64::NAN], "a", None, &[]),
            key(vec![0.0], "a", None, &[])
        );
        assert_ne!(
            key(vec![f64::INFINITY], "a", None, &[]),
            key(vec![f64::NEG_INFINITY], "a", None, &[])
        );
    }
}
