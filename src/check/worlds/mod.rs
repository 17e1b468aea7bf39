//! Lowering worlds: mazes (block, thin-wall and `size` + `wall`), roads and arenas.
//! One file each: [`maze`], [`road`], [`arena`].

mod arena;
mod maze;
mod objects;
mod road;
mod table;
