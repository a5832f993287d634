//! Seeded path-search worlds, behaviour test sets, and the task's rules.
//!
//! Data flows through these types in this order:
//!
//! * [`WorldSpec`]: a checked description of a world (kind, seed, size, corners).
//!   [`WorldSpec::new`] refuses parameters that cannot be met; after it,
//!   [`WorldSpec::generate`] cannot fail and is a pure function of the spec.
//! * [`World`]: a grid of [`Cell`]s (background, path, target) with its one
//!   validating function [`World::validate`], 8-bit grayscale PNG in
//!   ([`World::from_png`]) and out ([`World::to_png`]), ASCII and sha256.
//! * [`Layout`]: the path read back from a world as an ordered chain with its
//!   corners, for routes and behaviour-specific start filters.
//! * [`TestSet`]: lists of (world, start) — `standard`, `corner`, `above`, `below`
//!   and generated held-out sets — every start obeying [`is_valid_start`].
//! * [`task::Env`]: the task's rules (observation, step, reward, termination), so
//!   that any agent can be scored on any world.
//!
//! This crate knows nothing about learning.
//!
//! ```
//! use worldgen::{Kind, WorldParams, WorldSpec, World};
//!
//! let spec = WorldSpec::new(Kind::MultiCorner, 7, &WorldParams::default())?;
//! let world = spec.generate();
//! world.validate()?;
//! let png = world.to_png();
//! assert_eq!(World::from_png(&png, Some((70, 70)))?, world);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cell;
pub mod datasets;
mod error;
pub mod fsutil;
pub mod gen;
pub mod geom;
mod limits;
pub mod path;
mod spec;
pub mod task;
pub mod testset;
mod world;

pub use cell::Cell;
pub use error::{LoadError, SpecError, WorldError};
pub use fsutil::{read_capped, ReadError};
pub use path::{distances_to_target, is_valid_start, valid_starts, Layout, LayoutError};
pub use spec::{
    parse_size, CornerRange, Generator, Kind, TargetShape, WorldParams, WorldSpec, MAX_CORNERS,
    STATIC_SIZE,
};
pub use testset::{TestSet, TEST_SEED_BASE};
pub use world::{sha256_hex, World, SIZE_RANGE};
