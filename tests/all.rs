//! One integration-test binary; its modules mirror what they prove.

mod alloc;
mod axes;
mod bench_cli;
mod capacity;
mod chains;
mod cli;
mod codecs;
mod design;
mod drives;
mod every_output;
mod examples;
mod identities;
mod kernel;
mod layers;
mod malformed;
mod mjcf;
mod oracle;
mod payload_sweep;
mod props;
mod reduced;
mod run;
mod shard;
mod simulate;
mod streaming;
mod support;
mod validation;
