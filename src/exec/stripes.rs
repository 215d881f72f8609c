//! Stripes: fixed runs of [`STRIPE_BLOCKS`] reduction blocks of one job,
//! the unit in which envelopes are summed, sharded, checkpointed and
//! merged.
//!
//! A case's envelope is reduced in two fixed levels: blocks into their
//! stripe (in block order), then stripes into the total (in stripe order).
//! The tree depends on the block and stripe sizes alone, so a run split
//! into shards or resumed after a crash replays the very same additions
//! and gives bit-identical sums of squares, from stripe envelopes that are
//! small enough to store (one per 65 536 samples).

use crate::envelope::CaseEnvelope;
use crate::exec::REDUCTION_BLOCK;
use crate::plan::Plan;

/// Reduction blocks per stripe.
pub const STRIPE_BLOCKS: u64 = 256;

/// Samples per stripe (the last stripe of a job may be shorter).
pub const STRIPE_SAMPLES: u64 = STRIPE_BLOCKS * REDUCTION_BLOCK as u64;

/// The envelopes of one stripe, one per case of its job.
#[derive(Clone, Debug, PartialEq)]
pub struct StripeEnvelope {
    /// Job index in the plan.
    pub job: usize,
    /// Stripe index within the job: samples from `stripe * STRIPE_SAMPLES`.
    pub stripe: u64,
    /// Per case of the job, in case order.
    pub cases: Vec<CaseEnvelope>,
}

/// Folds block envelopes into stripes and hands back each stripe once it
/// is complete. Blocks of one job must arrive in sample order; blocks of
/// different jobs may interleave (the payload variants of one source are
/// computed together), so each job has its stripe open.
#[derive(Debug, Default)]
pub struct StripeReducer {
    /// The open stripe of each job that has one (a handful: one job, or
    /// the jobs of one source's payload variants).
    open: Vec<StripeEnvelope>,
}

impl StripeReducer {
    /// A reducer with no open stripe.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the block that starts at sample `start` of `job`; returns the
    /// job's previous stripe if this block begins a new one.
    pub fn add_block(
        &mut self,
        job: usize,
        start: u64,
        block: &[CaseEnvelope],
    ) -> Option<StripeEnvelope> {
        let stripe = start / STRIPE_SAMPLES;
        let fresh = || StripeEnvelope {
            job,
            stripe,
            cases: vec![CaseEnvelope::default(); block.len()],
        };
        let (slot, closed) = match self.open.iter().position(|s| s.job == job) {
            Some(i) if self.open[i].stripe == stripe => (i, None),
            Some(i) => (i, Some(std::mem::replace(&mut self.open[i], fresh()))),
            None => {
                self.open.push(fresh());
                (self.open.len() - 1, None)
            }
        };
        for (e, b) in self.open[slot].cases.iter_mut().zip(block) {
            e.merge(b);
        }
        closed
    }

    /// The stripes still open, in job order.
    pub fn finish(mut self) -> Vec<StripeEnvelope> {
        self.open.sort_by_key(|s| s.job);
        self.open
    }
}

/// Per-case totals, folding stripes into the envelope of their cases.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseTotals {
    /// Per case, in case order.
    pub envelopes: Vec<CaseEnvelope>,
}

impl CaseTotals {
    /// Empty envelopes for every case of `plan`.
    pub fn new(plan: &Plan) -> Self {
        Self {
            envelopes: vec![CaseEnvelope::default(); plan.cases.len()],
        }
    }

    /// Adds a stripe; stripes of a job must come in stripe order.
    pub fn add(&mut self, plan: &Plan, stripe: &StripeEnvelope) {
        let first = plan.jobs[stripe.job].first_case;
        for (e, s) in self.envelopes[first..].iter_mut().zip(&stripe.cases) {
            e.merge(s);
        }
    }
}

/// Stripes of a job of `samples` samples.
pub fn stripes_of(samples: u64) -> u64 {
    samples.div_ceil(STRIPE_SAMPLES)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::{Demand, Place};
    use crate::state::Status;

    fn block(tau: f64) -> Vec<CaseEnvelope> {
        let mut e = CaseEnvelope::default();
        let d = Demand {
            q: 0.5,
            qd: 0.1,
            tau_lo: tau,
            tau_hi: tau,
        };
        e.add(
            Status::Ok,
            &[d; 6],
            &Place {
                t: tau,
                pose: [0.0; 6],
            },
        );
        vec![e]
    }

    #[test]
    fn a_stripe_closes_when_the_next_of_its_job_begins() {
        let mut r = StripeReducer::new();
        let b = REDUCTION_BLOCK as u64;
        assert!(r.add_block(0, 0, &block(1.0)).is_none());
        assert!(r.add_block(0, b, &block(2.0)).is_none());
        let first = r.add_block(0, STRIPE_SAMPLES, &block(3.0)).expect("closed");
        assert_eq!((first.job, first.stripe), (0, 0));
        assert_eq!(first.cases[0].samples(), 2);
        // Another job's blocks, interleaved, leave job 0's stripe open.
        assert!(r.add_block(2, 0, &block(4.0)).is_none());
        assert!(r.add_block(1, 0, &block(5.0)).is_none());
        assert!(r.add_block(0, STRIPE_SAMPLES + b, &block(6.0)).is_none());
        let second = r.add_block(2, STRIPE_SAMPLES, &block(7.0)).expect("closed");
        assert_eq!(
            (second.job, second.stripe, second.cases[0].samples()),
            (2, 0, 1)
        );
        let open: Vec<_> = r
            .finish()
            .iter()
            .map(|s| (s.job, s.stripe, s.cases[0].samples()))
            .collect();
        assert_eq!(open, [(0, 1, 2), (1, 0, 1), (2, 1, 1)]);
    }

    #[test]
    fn stripes_cover_a_job() {
        assert_eq!(stripes_of(0), 0);
        assert_eq!(stripes_of(1), 1);
        assert_eq!(stripes_of(STRIPE_SAMPLES), 1);
        assert_eq!(stripes_of(STRIPE_SAMPLES + 1), 2);
    }
}
