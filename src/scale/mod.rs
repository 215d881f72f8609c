//! Scale-out: a run split into shards (`--shard K/N`, Slurm and
//! Kubernetes array variables), each shard written as checkpointed
//! segments listed in a manifest so that a killed run resumes where it
//! stopped, and the exact merge of shards into the files one unsharded run
//! writes. The engine ([`crate::exec`]) computes; this module decides which
//! samples, where their partial results go, and how they are put back
//! together; a design study's shards split its variants instead
//! (`designs`). The stripes whose envelopes the segments record are the
//! engine's reduction unit ([`crate::exec::stripes`]).

pub mod checkpoint;
pub mod designs;
pub mod manifest;
pub mod merge;
pub mod shard;
