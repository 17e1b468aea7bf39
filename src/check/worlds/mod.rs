//! Lowering worlds: mazes (block, thin-wall and `size` + `wall`), roads and arenas.
//! One file each: [`maze`], [`road`], [`arena`].

mod arena;
mod maze;
mod road;

use crate::registry::{Default as D, Param, Ty};

fn param(name: &'static str, ty: Ty, default: Option<D>, doc: &'static str) -> Param {
    Param {
        name,
        ty,
        default,
        optional: false,
        doc,
    }
}

fn unit_interval() -> Ty {
    Ty::Float { min: 0.0, max: 1.0 }
}

fn positive() -> Ty {
    Ty::Float {
        min: f64::MIN_POSITIVE,
        max: f64::MAX,
    }
}
