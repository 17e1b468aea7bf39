//! Constructors for signatures, shared by every component's module.

use super::Default as D;
use super::{EventSig, Family, Param, SignalSig, Signature, Ty, Variant};

/// A parameter with a default.
pub fn p(name: &'static str, ty: Ty, default: D, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default: Some(default),
        optional: false,
        doc,
    }
}

/// A parameter the script may leave out, which then is not set.
pub fn optional(name: &'static str, ty: Ty, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default: None,
        optional: true,
        doc,
    }
}

/// A parameter the script must give.
pub fn required(name: &'static str, ty: Ty, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default: None,
        optional: false,
        doc,
    }
}

pub fn int(min: i64, max: i64) -> Ty {
    Ty::Int { min, max }
}

pub fn positive_int() -> Ty {
    int(1, i64::from(u32::MAX))
}

pub fn float(min: f64, max: f64) -> Ty {
    Ty::Float { min, max }
}

pub fn positive() -> Ty {
    float(f64::MIN_POSITIVE, f64::MAX)
}

pub fn non_negative() -> Ty {
    float(0.0, f64::MAX)
}

pub fn unit_interval() -> Ty {
    float(0.0, 1.0)
}

/// A variant of a choice.
pub fn v(name: &'static str, doc: &'static str, params: Vec<Param>) -> Variant {
    Variant { name, doc, params }
}

pub fn choice(variants: Vec<Variant>) -> Ty {
    Ty::Choice(variants)
}

/// A component's signature, without events or signals.
pub fn component(name: &'static str, family: Family, doc: &'static str, params: Vec<Param>) -> Signature {
    Signature {
        name,
        family,
        doc,
        params,
        events: Vec::new(),
        signals: Vec::new(),
        less_than: Vec::new(),
        at_most: Vec::new(),
        rewards: None,
    }
}

/// An event without an object or argument.
pub fn event(name: &'static str, doc: &'static str) -> EventSig {
    EventSig {
        name,
        objects: &[],
        args: &[],
        at: &[],
        doc,
    }
}

/// An event followed by one of `object` (`reach goal`).
pub fn event_on(name: &'static str, object: &'static [&'static str], doc: &'static str) -> EventSig {
    EventSig {
        name,
        objects: object,
        args: &[],
        at: &[],
        doc,
    }
}

/// A signal with what it measures.
pub fn signal(name: &'static str, doc: &'static str) -> SignalSig {
    SignalSig { name, doc }
}
