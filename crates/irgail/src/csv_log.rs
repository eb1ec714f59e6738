//! Per-update CSV logs of resumable runs. A log's columns are the serde field names of its row
//! type, in declaration order; values are written as Rust's `Display` writes them (shortest
//! round-trip for floats), except the fields given a fixed number of decimals.
use anyhow::Result;
use serde::ser::{self, Impossible};
use serde::Serialize;
use std::path::Path;

/// The header line (without newline) of a log whose rows are `R`.
pub fn header<R: Serialize + Default>() -> String {
    fields(&R::default())
        .into_iter()
        .map(|(name, _)| name)
        .collect::<Vec<_>>()
        .join(",")
}

/// One row (without newline): the fields of `row`, those named in `decimals` with that many
/// decimals.
pub fn row<R: Serialize>(row: &R, decimals: &[(&str, usize)]) -> String {
    fields(row)
        .into_iter()
        .map(
            |(name, value)| match (value, decimals.iter().find(|d| d.0 == name)) {
                (Value::Float(x), Some(&(_, p))) => format!("{x:.p$}"),
                (v, _) => v.to_string(),
            },
        )
        .collect::<Vec<_>>()
        .join(",")
}

/// Rewrites the log at `path` as `header` plus the rows whose first column (the update or step
/// number) is ≤ `last`: what a run resumed from a checkpoint at `last` keeps.
pub fn truncate(path: &Path, header: &str, last: usize) -> Result<()> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut out = format!("{header}\n");
    for line in text.lines().skip(1) {
        if let Some(u) = line.split(',').next().and_then(|u| u.parse::<usize>().ok()) {
            if u <= last {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    irgail_learn::checkpoint::write_atomic(path, out.as_bytes())?;
    Ok(())
}

/// A field's value, kept apart from its text so that floats can be given decimals.
enum Value {
    Float(f64),
    Text(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Float(x) => write!(f, "{x}"),
            Value::Text(t) => f.write_str(t),
        }
    }
}

/// (name, value) of every field of a flat struct of numbers, booleans and strings.
fn fields<R: Serialize>(row: &R) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    row.serialize(Ser {
        out: &mut out,
        field: None,
    })
    .unwrap_or_else(|e| panic!("a CSV row type must be a flat struct of scalars: {e}"));
    out
}

#[derive(Debug)]
struct Unsupported(String);

impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Unsupported {}
impl ser::Error for Unsupported {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Unsupported(msg.to_string())
    }
}

/// Serializes a row (`field` = `None`: it must be a struct) or one of its fields (a scalar,
/// appended to `out` under the field's name).
struct Ser<'a> {
    out: &'a mut Vec<(String, Value)>,
    field: Option<&'static str>,
}

impl Ser<'_> {
    fn push(self, v: Value) -> Result<(), Unsupported> {
        let name = self
            .field
            .ok_or_else(|| Unsupported("a row that is not a struct".into()))?;
        self.out.push((name.to_string(), v));
        Ok(())
    }
}

fn unsupported<T>(what: &str) -> Result<T, Unsupported> {
    Err(Unsupported(format!("{what} is not a CSV column")))
}

macro_rules! display_scalars {
    ($($method:ident: $ty:ty),*) => {$(
        fn $method(self, v: $ty) -> Result<(), Unsupported> {
            self.push(Value::Text(v.to_string()))
        }
    )*};
}

impl ser::Serializer for Ser<'_> {
    type Ok = ();
    type Error = Unsupported;
    type SerializeSeq = Impossible<(), Unsupported>;
    type SerializeTuple = Impossible<(), Unsupported>;
    type SerializeTupleStruct = Impossible<(), Unsupported>;
    type SerializeTupleVariant = Impossible<(), Unsupported>;
    type SerializeMap = Impossible<(), Unsupported>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<(), Unsupported>;

    display_scalars!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_f32: f32, serialize_char: char, serialize_str: &str);
    fn serialize_f64(self, v: f64) -> Result<(), Unsupported> {
        self.push(Value::Float(v))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), Unsupported> {
        unsupported("bytes")
    }
    fn serialize_none(self) -> Result<(), Unsupported> {
        self.push(Value::Text(String::new()))
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> Result<(), Unsupported> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Unsupported> {
        self.push(Value::Text(String::new()))
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Unsupported> {
        self.push(Value::Text(String::new()))
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), Unsupported> {
        self.push(Value::Text(variant.to_string()))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), Unsupported> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Unsupported> {
        unsupported("an enum with data")
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, Unsupported> {
        unsupported("a sequence")
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, Unsupported> {
        unsupported("a tuple")
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        unsupported("a tuple struct")
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        unsupported("an enum with data")
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        unsupported("a map")
    }
    fn serialize_struct(self, name: &'static str, _: usize) -> Result<Self, Unsupported> {
        match self.field {
            None => Ok(self),
            Some(_) => unsupported(&format!("a nested struct ({name})")),
        }
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        unsupported("an enum with data")
    }
}

impl ser::SerializeStruct for Ser<'_> {
    type Ok = ();
    type Error = Unsupported;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        value.serialize(Ser {
            out: self.out,
            field: Some(key),
        })
    }
    fn end(self) -> Result<(), Unsupported> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    #[derive(Serialize, Default)]
    struct Example {
        step: usize,
        loss: f64,
        seconds: f64,
        small: f64,
        missing: f64,
        done: bool,
    }

    #[test]
    fn columns_are_the_field_names_and_values_are_written_as_display_writes_them() {
        assert_eq!(header::<Example>(), "step,loss,seconds,small,missing,done");
        let r = Example {
            step: 12,
            loss: 0.1 + 0.2,
            seconds: 2.0 / 3.0,
            small: 1e-7,
            missing: f64::NAN,
            done: true,
        };
        assert_eq!(
            row(&r, &[("seconds", 4), ("missing", 1)]),
            "12,0.30000000000000004,0.6667,0.0000001,NaN,true"
        );
    }

    #[test]
    fn a_nested_struct_is_refused_by_name() {
        #[derive(Serialize, Default)]
        struct Nested {
            inner: Example,
        }
        let e = std::panic::catch_unwind(header::<Nested>).expect_err("refused");
        let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(msg.contains("a nested struct (Example)"), "{msg}");
    }
}
