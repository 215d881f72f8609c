//! One integration-test binary; its modules mirror what they prove.

mod alloc;
mod bench_cli;
mod capacity;
mod cli;
mod drives;
mod identities;
mod kernel;
mod malformed;
mod oracle;
mod payload_sweep;
mod props;
mod run;
mod shard;
mod simulate;
mod ups;
mod validation;
