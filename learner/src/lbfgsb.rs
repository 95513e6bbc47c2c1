//! The minimiser of one start of the bandwidth fit.
//!
//! A projected L-BFGS with an active set, run in the scaled variables
//! `v_j = w_j · var(x_j)` (dimensionless, so one tolerance fits every feature):
//! 1. the *free* set holds the variables with `v_j > 0` or with a negative gradient (a pinned
//!    weight that wants to grow); the others stay at exactly 0 for this step;
//! 2. the direction is the L-BFGS two-loop product (memory `memory` pairs) on the free set,
//!    or steepest descent when there is no memory or the product is not a descent direction;
//! 3. a projected backtracking line search `v(t) = max(0, v + t·dir)` halves t from 1 until
//!    the Armijo condition `L(v(t)) ≤ L(v) + 1e-4 ∇L·(v(t) − v)` holds: the projection is what
//!    lands weights exactly on 0;
//! 4. gradients are computed for the free set only (a pinned weight's gradient is not needed
//!    while it stays pinned, and skipping it is what makes late steps cheap); when the reduced
//!    problem converges, one full gradient checks the pinned weights, and any whose gradient
//!    is below `-pgtol` (it wants to grow) is released and the iterations go on;
//! 5. it stops, after that full check releases nothing, on the first of: the projected-
//!    gradient infinity norm ≤ `pgtol`; the relative loss decrease
//!    `(L_old − L_new)/max(|L_old|, |L_new|, 1) ≤ ftol`; a line search that finds no decrease
//!    even along steepest descent; or at `max_iter` iterations. Never on a time budget.

use crate::fit::{ACTIVE_THRESHOLD, FitParams, StartReport, Stop};
use crate::loo::LooProblem;

/// The Armijo constant of the line search.
const ARMIJO: f64 = 1e-4;
/// Halvings of the step before a line search gives up.
const MAX_HALVINGS: usize = 40;

impl FitParams {
    /// One projected L-BFGS run from scaled start `v` (see the module documentation).
    pub(crate) fn minimise(&self, problem: &LooProblem, mut v: Vec<f64>) -> StartReport {
        let variance = problem.variance();
        let d = v.len();
        let movable: Vec<usize> = (0..d).filter(|&j| variance[j] > 0.0).collect();
        for j in 0..d {
            if variance[j] <= 0.0 || !v[j].is_finite() || v[j] < 0.0 {
                v[j] = 0.0;
            }
        }
        // The loss with the scaled gradient of `features` (other components left at 0).
        let evaluate = |v: &[f64], features: &[usize]| -> (f64, Vec<f64>) {
            let w: Vec<f64> = (0..d)
                .map(|j| {
                    if variance[j] > 0.0 {
                        v[j] / variance[j]
                    } else {
                        0.0
                    }
                })
                .collect();
            let (loss, mut g) = problem.evaluate(&w, Some(features));
            for &j in features {
                g[j] /= variance[j];
            }
            (loss, g)
        };
        let (mut loss, mut grad) = evaluate(&v, &movable);
        // Gradient components computed at the current point; the others are stale values of
        // weights pinned at 0 whose gradient pointed outward when last computed.
        let mut fresh = vec![true; d];
        let mut memory = Lbfgs::new(self.memory);
        let mut iterations = 0;
        let mut iterations_at_check = None;
        let stop = loop {
            let free: Vec<usize> = movable
                .iter()
                .copied()
                .filter(|&j| v[j] > 0.0 || (fresh[j] && grad[j] < 0.0))
                .collect();
            let pg = free.iter().fold(0.0_f64, |m, &j| m.max(grad[j].abs()));
            let inner_stop = if pg <= self.pgtol {
                Some(Stop::ProjectedGradient)
            } else if iterations >= self.max_iter {
                break Stop::MaxIterations;
            } else {
                None
            };
            let step = match inner_stop {
                Some(_) => None,
                None => self.step(&mut memory, &v, loss, &grad, &free, &evaluate),
            };
            let inner_stop = match (inner_stop, step) {
                (Some(stop), _) => stop,
                (None, None) => Stop::LineSearch,
                (None, Some((v_new, loss_new, grad_new))) => {
                    iterations += 1;
                    let mut merged = grad.clone();
                    fresh.iter_mut().for_each(|f| *f = false);
                    for &j in &free {
                        merged[j] = grad_new[j];
                        fresh[j] = true;
                    }
                    memory.push(&v, &v_new, &grad, &merged);
                    let decrease = (loss - loss_new) / loss.abs().max(loss_new.abs()).max(1.0);
                    v = v_new;
                    loss = loss_new;
                    grad = merged;
                    if decrease > self.ftol {
                        continue;
                    }
                    Stop::RelativeLoss
                }
            };
            // The reduced problem has converged: check the pinned weights with a full
            // gradient, and go on if one of them wants to grow (unless nothing moved since the
            // last check, which would only repeat it).
            if fresh.iter().zip(variance).all(|(&f, &var)| f || var <= 0.0)
                || iterations_at_check == Some(iterations)
            {
                break inner_stop;
            }
            iterations_at_check = Some(iterations);
            (loss, grad) = evaluate(&v, &movable);
            fresh.iter_mut().for_each(|f| *f = true);
            let released = movable
                .iter()
                .any(|&j| v[j] == 0.0 && -grad[j] > self.pgtol);
            if !released {
                break inner_stop;
            }
            memory.clear();
        };
        let active = (0..d).filter(|&j| v[j] > ACTIVE_THRESHOLD).collect();
        let weights = (0..d)
            .map(|j| {
                if variance[j] > 0.0 {
                    v[j] / variance[j]
                } else {
                    0.0
                }
            })
            .collect();
        StartReport {
            loss,
            iterations,
            active,
            stop,
            weights,
        }
    }

    /// One projected L-BFGS step on the free set, falling back to steepest descent once;
    /// the new point, its loss and its gradient on the free set.
    fn step(
        &self,
        memory: &mut Lbfgs,
        v: &[f64],
        loss: f64,
        grad: &[f64],
        free: &[usize],
        evaluate: &impl Fn(&[f64], &[usize]) -> (f64, Vec<f64>),
    ) -> Option<(Vec<f64>, f64, Vec<f64>)> {
        loop {
            let dir = memory.direction(grad, free, v);
            if let Some(found) = line_search(v, loss, grad, &dir, free, evaluate) {
                return Some(found);
            }
            if memory.is_empty() {
                return None;
            }
            memory.clear();
        }
    }
}

/// The projected backtracking line search: the first `t = 2^-k` meeting the Armijo condition,
/// with the new point's loss and gradient; `None` if none decreases the loss.
fn line_search(
    v: &[f64],
    loss: f64,
    grad: &[f64],
    dir: &[f64],
    free: &[usize],
    evaluate: &impl Fn(&[f64], &[usize]) -> (f64, Vec<f64>),
) -> Option<(Vec<f64>, f64, Vec<f64>)> {
    let mut t = 1.0;
    for _ in 0..MAX_HALVINGS {
        let mut trial = v.to_vec();
        let mut predicted = 0.0;
        for &j in free {
            trial[j] = (v[j] + t * dir[j]).max(0.0);
            predicted += grad[j] * (trial[j] - v[j]);
        }
        if predicted < 0.0 {
            let (trial_loss, trial_grad) = evaluate(&trial, free);
            if trial_loss <= loss + ARMIJO * predicted {
                return Some((trial, trial_loss, trial_grad));
            }
        } else if trial == v {
            return None;
        }
        t *= 0.5;
    }
    None
}

/// The L-BFGS memory of (s, y) pairs.
struct Lbfgs {
    capacity: usize,
    pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Lbfgs {
    fn new(capacity: usize) -> Self {
        Self {
            capacity,
            pairs: std::collections::VecDeque::new(),
        }
    }

    fn clear(&mut self) {
        self.pairs.clear();
    }

    fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Stores the pair of a step if its curvature `s·y` is positive enough.
    fn push(&mut self, v: &[f64], v_new: &[f64], g: &[f64], g_new: &[f64]) {
        let s: Vec<f64> = v_new.iter().zip(v).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = g_new.iter().zip(g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-10 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() && sy > 0.0 {
            if self.pairs.len() == self.capacity {
                self.pairs.pop_front();
            }
            self.pairs.push_back((s, y));
        }
    }

    /// The descent direction on the free set: `−H g` from the memory (two-loop recursion over
    /// the free coordinates), or scaled steepest descent without memory.
    fn direction(&self, grad: &[f64], free: &[usize], v: &[f64]) -> Vec<f64> {
        let mut dir = vec![0.0; grad.len()];
        let restricted = |a: &[f64], b: &[f64]| free.iter().map(|&j| a[j] * b[j]).sum::<f64>();
        if self.pairs.is_empty() {
            // No curvature yet: a steepest-descent step whose largest move is the size of the
            // largest weight (at least 1e-3), for the line search to refine.
            let gmax = free.iter().fold(0.0_f64, |m, &j| m.max(grad[j].abs()));
            let vmax = free.iter().fold(1e-3_f64, |m, &j| m.max(v[j]));
            let scale = if gmax > 0.0 { vmax / gmax } else { 0.0 };
            for &j in free {
                dir[j] = -scale * grad[j];
            }
            return dir;
        }
        let mut q: Vec<f64> = grad.to_vec();
        let mut alphas = Vec::with_capacity(self.pairs.len());
        for (s, y) in self.pairs.iter().rev() {
            let sy = restricted(s, y);
            if sy <= 0.0 {
                alphas.push(0.0);
                continue;
            }
            let a = restricted(s, &q) / sy;
            for &j in free {
                q[j] -= a * y[j];
            }
            alphas.push(a);
        }
        let gamma = match self.pairs.back() {
            Some((s, y)) => {
                let (sy, yy) = (restricted(s, y), restricted(y, y));
                if sy > 0.0 && yy > 0.0 { sy / yy } else { 1.0 }
            }
            None => 1.0,
        };
        for &j in free {
            q[j] *= gamma;
        }
        for ((s, y), a) in self.pairs.iter().zip(alphas.iter().rev()) {
            let sy = restricted(s, y);
            if sy <= 0.0 {
                continue;
            }
            let b = restricted(y, &q) / sy;
            for &j in free {
                q[j] += (a - b) * s[j];
            }
        }
        let descent = restricted(&q, grad);
        if descent > 0.0 {
            for &j in free {
                dir[j] = -q[j];
            }
        } else {
            // Not a descent direction on the free set: fall back to scaled steepest descent.
            return Self::new(self.capacity).direction(grad, free, v);
        }
        dir
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
