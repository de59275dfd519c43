//! Design studies (issue 7): sweeps of design variants, the result cache, shards, design
//! comparison, and stale tables regenerated before a run. docs/studies.md is the user guide.
//!
//! A variant is materialised as files (the approach chosen here, rather than mutating the
//! loaded structs): the sweep's base tractor, steering-unit model and manoeuvre files are read
//! as TOML documents, the variant's keys are overridden by dotted path with unit strings, the
//! transformed tables (valve flow areas, leaf spring) and generated geometry are written
//! beside them, and the result is loaded with the ordinary loaders
//! ([`crate::model::Model::load`], [`crate::vehicle::config::TractorConfig::load`],
//! [`crate::vehicle::manoeuvre::Manoeuvre::load`]), so every bound and unit check of a model
//! file also applies to a variant, and the content hash of those files is the cache key.
//!
//! * [`quantity_text`]: arithmetic on `"<number> <unit>"` strings.
//! * [`overrides`]: dotted-path overrides of TOML documents.
//! * [`sweep_file`]: the sweep file (`sim/sweeps/*.toml`) and its expansion into variants.
//! * [`valve_csv`], [`spring_csv`]: in-memory valve and spring tables and their transforms.
//! * [`geometry_variant`]: reference-valve parameters → meshes → flow-area table.
//! * [`materialise`]: a variant's input files and its cache key.
//! * [`record`], [`metrics`]: what a run leaves in the cache; the loop metrics of a study.
//! * [`runner`]: variants in parallel through the cache.
//! * [`report`]: metrics.csv, summary.txt, overlay plots.
//! * [`shard`]: `--shard i/n` and merging the shards.
//! * [`freshness`]: stale tables regenerated through the geometry library.
//! * [`compare`]: two designs side by side.
//! * [`simulate`]: the tractor run of one materialised variant.

pub mod compare;
pub mod freshness;
pub mod geometry_variant;
pub mod materialise;
pub mod metrics;
pub mod overrides;
pub mod quantity_text;
pub mod record;
pub mod report;
pub mod runner;
pub mod shard;
pub mod simulate;
pub mod spring_csv;
pub mod sweep_file;
pub mod valve_csv;
