//! One integration-test binary; its modules mirror what they prove.

mod oracle;
mod identities;
mod validation;
mod run;
