//! Closed-loop simulation of a [`Plant`] under the [`RobustControlLaw`] with fixed
//! gains, an external load and a reference given as closures.
//!
//! The state is `y = [q (n), q' (n), z (n - n_mc)]`. The controller sees the
//! plant's state and the external load exactly (ideal sensors); the *true*
//! plant and the plant the controller's regressor comes from may differ in
//! their parameters (the controller uses only `Y` and its own Θ0).

use std::cell::RefCell;

use crate::plant::{DynamicsWork, Plant, forward_dynamics};
use crate::robust::{Desired, GainSet, LawWork, RobustControlLaw};

/// A reference trajectory: writes `q_d, q_d', q_d''` at time `t`.
pub trait Reference {
    /// Writes the desired position, velocity and acceleration at `t_s`.
    fn sample(&self, t_s: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
}

impl<F: Fn(f64, &mut [f64], &mut [f64], &mut [f64])> Reference for F {
    fn sample(&self, t_s: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        self(t_s, q, qd, qdd);
    }
}

struct Buffers {
    law: LawWork,
    dynamics: DynamicsWork,
    qd_ref: [Vec<f64>; 3],
    t_ext: Vec<f64>,
    u: Vec<f64>,
    tau: Vec<f64>,
}

/// The closed loop `plant + law` as an [`ode::OdeSystem`].
pub struct FixedGainLoop<'a, P: Plant, R: Reference, E: Fn(f64, &[f64], &[f64], &mut [f64])> {
    plant: &'a P,
    law: &'a RobustControlLaw,
    gains: &'a GainSet,
    reference: R,
    external: E,
    buffers: RefCell<Buffers>,
}

impl<'a, P: Plant, R: Reference, E: Fn(f64, &[f64], &[f64], &mut [f64])>
    FixedGainLoop<'a, P, R, E>
{
    /// The loop of `plant` driven by `law` with `gains`, following
    /// `reference`, with external load `external(t, q, q', te)` (the `Te` of
    /// Thesis eq. (5.3), left-hand side).
    pub fn new(
        plant: &'a P,
        law: &'a RobustControlLaw,
        gains: &'a GainSet,
        reference: R,
        external: E,
    ) -> Self {
        let n = plant.dof();
        let buffers = Buffers {
            law: LawWork::new(n, law.theta0().len()),
            dynamics: DynamicsWork::new(n),
            qd_ref: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            t_ext: vec![0.0; n],
            u: vec![0.0; n],
            tau: vec![0.0; n],
        };
        Self { plant, law, gains, reference, external, buffers: RefCell::new(buffers) }
    }

    /// Control `u` and sliding variable `r` at state `y`, time `t`.
    pub fn control(&self, t: f64, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut dy = vec![0.0; y.len()];
        ode::OdeSystem::rhs(self, t, y, &mut dy);
        let b = self.buffers.borrow();
        (b.u.clone(), b.law.r().to_vec())
    }
}

impl<P: Plant, R: Reference, E: Fn(f64, &[f64], &[f64], &mut [f64])> ode::OdeSystem
    for FixedGainLoop<'_, P, R, E>
{
    fn dim(&self) -> usize {
        2 * self.plant.dof() + self.law.impedance_joints()
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.plant.dof();
        let b = &mut *self.buffers.borrow_mut();
        let (q, rest) = y.split_at(n);
        let (qd, z) = rest.split_at(n);
        let [rq, rqd, rqdd] = &mut b.qd_ref;
        self.reference.sample(t, rq, rqd, rqdd);
        (self.external)(t, q, qd, &mut b.t_ext);
        let (dq, rest) = dydt.split_at_mut(n);
        let (dqd, dz) = rest.split_at_mut(n);
        self.law.evaluate(
            self.plant,
            self.gains,
            q,
            qd,
            Desired { q: rq, qd: rqd, qdd: rqdd },
            z,
            &b.t_ext,
            &mut b.u,
            dz,
            &mut b.law,
        );
        for i in 0..n {
            b.tau[i] = b.u[i] - b.t_ext[i];
        }
        dq.copy_from_slice(qd);
        if forward_dynamics(self.plant, q, qd, &b.tau, dqd, &mut b.dynamics).is_err() {
            // A singular mass matrix: make the integrator report divergence.
            dqd.fill(f64::NAN);
        }
    }
}
