//! Typed reads of a checked component's parameters.
//!
//! The checker guarantees that every parameter is present and well typed, so
//! a read here can only fail for a spec edited by hand (a RON file given to
//! `reach run`); such faults are [`BuildError`]s naming the item and the
//! parameter, never panics. Only a component's own module reads its
//! parameters by key.

use super::{Component, Value};

/// A fault in a spec: an item that cannot be built as written, or whose
/// buffers cannot be allocated.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildError(pub String, pub Cause);

/// Why an item cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// The spec says something the component cannot be built from.
    Spec,
    /// The memory its buffers need cannot be allocated.
    Memory,
}

impl BuildError {
    /// Item `item` needs more memory than it can get.
    pub fn out_of_memory(item: &str, what: impl std::fmt::Display) -> BuildError {
        BuildError(format!("spec item `{item}`: {what}"), Cause::Memory)
    }
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BuildError {}

/// The fault `what` of spec item `item`.
pub fn fault(item: &str, what: impl std::fmt::Display) -> BuildError {
    BuildError(format!("spec item `{item}`: {what}"), Cause::Spec)
}

/// The parameters of component `c` of spec item `item`.
#[derive(Clone, Copy)]
pub struct Params<'a> {
    pub item: &'a str,
    pub c: &'a Component,
}

impl<'a> Params<'a> {
    pub fn new(item: &'a str, c: &'a Component) -> Params<'a> {
        Params { item, c }
    }

    /// The same item's nested component `c` (a variant's arguments).
    pub fn of(&self, c: &'a Component) -> Params<'a> {
        Params { item: self.item, c }
    }

    /// The component's name.
    pub fn name(&self) -> &'a str {
        &self.c.name
    }

    /// Whether the parameter is present (optional parameters may be absent).
    pub fn has(&self, key: &str) -> bool {
        self.c.params.contains_key(key)
    }

    /// A fault of this item.
    pub fn fault(&self, what: impl std::fmt::Display) -> BuildError {
        fault(self.item, what)
    }

    pub fn get(&self, key: &str) -> Result<&'a Value, BuildError> {
        self.c
            .params
            .get(key)
            .ok_or_else(|| fault(self.item, format!("`{}` has no parameter `{key}`", self.c.name)))
    }

    pub fn int(&self, key: &str) -> Result<i64, BuildError> {
        match self.get(key)? {
            Value::Int(n) => Ok(*n),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an integer, found {other:?}"),
            )),
        }
    }

    pub fn uint(&self, key: &str) -> Result<u32, BuildError> {
        let n = self.int(key)?;
        u32::try_from(n).map_err(|_| fault(self.item, format!("`{key}` = {n} is out of range")))
    }

    pub fn float(&self, key: &str) -> Result<f64, BuildError> {
        match self.get(key)? {
            Value::Float(x) => Ok(*x),
            Value::Int(n) => Ok(*n as f64),
            other => Err(fault(self.item, format!("`{key}` should be a number, found {other:?}"))),
        }
    }

    pub fn call(&self, key: &str) -> Result<&'a Component, BuildError> {
        match self.get(key)? {
            Value::Call(c) => Ok(c),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an option, found {other:?}"),
            )),
        }
    }

    pub fn reference(&self, key: &str) -> Result<&'a str, BuildError> {
        match self.get(key)? {
            Value::Ref(id) => Ok(id),
            other => Err(fault(
                self.item,
                format!("`{key}` should name an item, found {other:?}"),
            )),
        }
    }

    pub fn boolean(&self, key: &str) -> Result<bool, BuildError> {
        match self.get(key)? {
            Value::Bool(b) => Ok(*b),
            other => Err(fault(
                self.item,
                format!("`{key}` should be true or false, found {other:?}"),
            )),
        }
    }

    pub fn ints(&self, key: &str) -> Result<Vec<usize>, BuildError> {
        match self.get(key)? {
            Value::List(items) => items
                .iter()
                .map(|v| match v {
                    Value::Int(n) if *n > 0 => Ok(*n as usize),
                    other => Err(fault(
                        self.item,
                        format!("`{key}` should list positive integers, found {other:?}"),
                    )),
                })
                .collect(),
            other => Err(fault(self.item, format!("`{key}` should be a list, found {other:?}"))),
        }
    }

    pub fn size(&self, key: &str) -> Result<usize, BuildError> {
        let n = self.int(key)?;
        usize::try_from(n)
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| fault(self.item, format!("`{key}` = {n} must be positive")))
    }

    /// A bare word or the name of a variant.
    pub fn word(&self, key: &str) -> Result<&'a str, BuildError> {
        match self.get(key)? {
            Value::Call(c) => Ok(&c.name),
            Value::Word(w) => Ok(w),
            other => Err(fault(
                self.item,
                format!("`{key}` should be an option, found {other:?}"),
            )),
        }
    }
}
