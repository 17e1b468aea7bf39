//! The `order:` stage's orderers as the registry lists them: each one's
//! signature and how its parameters become an [`Orderer`] (the algorithms
//! are in [`super::order`]).

use super::order::Orderer;
use crate::signature::params::{choice, component, non_negative, p, positive_int, unit_interval, v};
use crate::signature::{Default as D, Family, Param, Signature, Ty};
use crate::spec::{BuildError, Params};

/// Where an order's costs come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distance {
    /// Shortest-path hops in the road graph.
    Graph,
    /// The navigator's learned value.
    Value,
}

/// An orderer as the registry lists it.
pub struct OrdererDescriptor {
    pub signature: fn() -> Signature,
    pub build: fn(Params<'_>) -> Result<Orderer, BuildError>,
}

/// The orderer of `order:` component `p` and where its costs come from.
pub fn build(descriptor: &OrdererDescriptor, p: Params<'_>) -> Result<(Orderer, Distance), BuildError> {
    let distance = match p.call("distance")?.name.as_str() {
        "value" => Distance::Value,
        _ => Distance::Graph,
    };
    Ok(((descriptor.build)(p)?, distance))
}

fn distance() -> Param {
    p(
        "distance",
        choice(vec![
            v("graph", "shortest-path length in the road graph", vec![]),
            v("value", "the navigator's learned value", vec![]),
        ]),
        D::Word("graph"),
        "what distance between targets the order minimises",
    )
}

fn refine() -> Param {
    p("two_opt", Ty::Bool, D::Bool(false), "refine the tour with 2-opt")
}

/// `nearest_neighbour`.
pub static NEAREST_NEIGHBOUR: OrdererDescriptor = OrdererDescriptor {
    signature: || {
        component(
            "nearest_neighbour",
            Family::Orderer,
            "visit the nearest remaining target next",
            vec![distance(), refine()],
        )
    },
    build: |p| {
        Ok(Orderer::NearestNeighbour {
            two_opt: p.boolean("two_opt")?,
        })
    },
};

/// `aco`: ant colony optimisation.
pub static ACO: OrdererDescriptor = OrdererDescriptor {
    signature: || {
        component(
            "aco",
            Family::Orderer,
            "ant colony optimisation over the targets",
            vec![
                p("ants", positive_int(), D::Int(20), "ants per iteration"),
                p("iterations", positive_int(), D::Int(100), "iterations"),
                p("alpha", non_negative(), D::Float(1.0), "pheromone weight"),
                p("beta", non_negative(), D::Float(2.0), "distance weight"),
                p("rho", unit_interval(), D::Float(0.5), "evaporation rate"),
                distance(),
                refine(),
            ],
        )
    },
    build: |p| {
        Ok(Orderer::Aco {
            ants: p.size("ants")?,
            iterations: p.size("iterations")?,
            alpha: p.float("alpha")?,
            beta: p.float("beta")?,
            rho: p.float("rho")?,
            two_opt: p.boolean("two_opt")?,
        })
    },
};

/// `exact`: Held–Karp.
pub static EXACT: OrdererDescriptor = OrdererDescriptor {
    signature: || {
        component(
            "exact",
            Family::Orderer,
            "exact shortest tour (Held-Karp); refuses more than 15 targets",
            vec![distance()],
        )
    },
    build: |_| Ok(Orderer::Exact),
};

/// `two_opt`: nearest neighbour refined by local search.
pub static TWO_OPT: OrdererDescriptor = OrdererDescriptor {
    signature: || {
        component(
            "two_opt",
            Family::Orderer,
            "nearest-neighbour tour refined with 2-opt",
            vec![distance()],
        )
    },
    build: |_| Ok(Orderer::TwoOpt),
};
