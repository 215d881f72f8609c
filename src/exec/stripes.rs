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

/// Folds block envelopes into stripes and hands back each stripe as soon
/// as its last block is in. Blocks of one job must arrive in sample order;
/// blocks of different jobs may interleave (the payload variants of one
/// source are computed together), so each job has its stripe open.
#[derive(Debug)]
pub struct StripeReducer {
    /// The open stripe of each job that has one: one, or the jobs of one
    /// group of payload variants.
    open: Vec<StripeEnvelope>,
    /// Samples of each job of the plan, where its last stripe ends.
    samples: Vec<u64>,
}

impl StripeReducer {
    /// A reducer for the jobs of `plan`, with no open stripe.
    pub fn new(plan: &Plan) -> Self {
        Self {
            open: Vec::new(),
            samples: plan.jobs.iter().map(|j| j.samples).collect(),
        }
    }

    /// Adds the block of samples `start..end` of `job`; returns the job's
    /// stripe if this block completes it (reaches the stripe's or the
    /// job's end).
    pub fn add_block(
        &mut self,
        job: usize,
        start: u64,
        end: u64,
        block: &[CaseEnvelope],
    ) -> Option<StripeEnvelope> {
        let stripe = start / STRIPE_SAMPLES;
        let slot = match self.open.iter().position(|s| s.job == job) {
            Some(i) => i,
            None => {
                self.open.push(StripeEnvelope {
                    job,
                    stripe,
                    cases: vec![CaseEnvelope::default(); block.len()],
                });
                self.open.len() - 1
            }
        };
        let open = &mut self.open[slot];
        debug_assert_eq!(open.stripe, stripe, "job {job}: a stripe left incomplete");
        for (e, b) in open.cases.iter_mut().zip(block) {
            e.merge(b);
        }
        let last = ((stripe + 1) * STRIPE_SAMPLES).min(self.samples[job]);
        (end >= last).then(|| self.open.swap_remove(slot))
    }

    /// The stripes still open (of ranges that end inside a stripe), in job
    /// order.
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
    fn a_stripe_closes_with_its_last_block_whatever_other_jobs_interleave() {
        let job = |samples| crate::plan::Job {
            payload: 0,
            source: crate::plan::Source::Trajectory(0),
            samples,
            first_case: 0,
            cases: 1,
        };
        let plan = Plan {
            jobs: vec![job(STRIPE_SAMPLES + 300), job(500), job(2 * STRIPE_SAMPLES)],
            cases: Vec::new(),
            total_samples: 0,
        };
        let mut r = StripeReducer::new(&plan);
        let b = REDUCTION_BLOCK as u64;
        assert!(r.add_block(0, 0, b, &block(1.0)).is_none());
        // Another job's blocks between job 0's.
        assert!(r.add_block(2, 0, STRIPE_SAMPLES - 1, &block(4.0)).is_none());
        assert!(r.add_block(1, 0, b, &block(5.0)).is_none());
        let first = r
            .add_block(0, b, STRIPE_SAMPLES, &block(2.0))
            .expect("job 0's first stripe is complete");
        assert_eq!(
            (first.job, first.stripe, first.cases[0].samples()),
            (0, 0, 2)
        );
        let short = r.add_block(1, b, 500, &block(6.0)).expect("job 1 ends");
        assert_eq!(
            (short.job, short.stripe, short.cases[0].samples()),
            (1, 0, 2)
        );
        let tail = r
            .add_block(0, STRIPE_SAMPLES, STRIPE_SAMPLES + 300, &block(3.0))
            .expect("job 0 ends");
        assert_eq!((tail.job, tail.stripe, tail.cases[0].samples()), (0, 1, 1));
        // A range that ends inside a stripe leaves it to `finish`.
        let open: Vec<_> = r
            .finish()
            .iter()
            .map(|s| (s.job, s.stripe, s.cases[0].samples()))
            .collect();
        assert_eq!(open, [(2, 0, 1)]);
    }

    #[test]
    fn stripes_cover_a_job() {
        assert_eq!(stripes_of(0), 0);
        assert_eq!(stripes_of(1), 1);
        assert_eq!(stripes_of(STRIPE_SAMPLES), 1);
        assert_eq!(stripes_of(STRIPE_SAMPLES + 1), 2);
    }
}
