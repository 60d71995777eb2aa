//! Knee energy along the reference and the split of a run's knee energy.

use hiprobot_dynamics::ground::GroundContact;
use nalgebra::Vector4;

use super::StrideSetup;
use crate::fsm::GaitState;
use crate::physics::{KneeEnergyReport, KneeEnergySplit, RobotReferenceEnergy, SwitchRecord};
use crate::sim::Reference;

impl StrideSetup {
    /// The split of [`KneeEnergyReport`] from the accumulators at every switch
    /// and at the end, and the reference part by quadrature.
    pub(super) fn knee_energy_report(
        &self,
        initial: GaitState,
        log: &[SwitchRecord],
        end_accumulators_j: [f64; 4],
        total_j: f64,
        t0_s: f64,
        t_end_s: f64,
    ) -> KneeEnergyReport {
        let windows: Vec<(f64, f64)> = log.iter().map(|r| (r.t_s, r.window_end_s)).collect();
        let mut per_state = vec![KneeEnergySplit::default(); crate::fsm::STATE_COUNT];
        let mut stride = KneeEnergySplit::default();
        let mut state = initial;
        let mut start = (t0_s, [0.0; 4]);
        let ends = log.iter().map(|r| (r.t_s, r.knee_accumulators_j, Some(r.to)));
        for (t_s, acc, next) in ends.chain(std::iter::once((t_end_s, end_accumulators_j, None))) {
            let d = [0, 1, 2, 3].map(|k| acc[k] - start.1[k]);
            let reference = self.reference_knee_energy_outside(start.0, t_s, &windows);
            let part = KneeEnergySplit {
                reference_tracking_j: reference,
                inertia_gravity_deviation_j: d[0] - reference,
                vertical_ground_j: d[1],
                horizontal_friction_j: d[2],
                switching_transient_j: d[3],
                total_j: d[0] + d[1] + d[2] + d[3],
                residual_j: 0.0,
            };
            for (into, p) in [(&mut per_state[state.index()], part), (&mut stride, part)] {
                into.reference_tracking_j += p.reference_tracking_j;
                into.inertia_gravity_deviation_j += p.inertia_gravity_deviation_j;
                into.vertical_ground_j += p.vertical_ground_j;
                into.horizontal_friction_j += p.horizontal_friction_j;
                into.switching_transient_j += p.switching_transient_j;
                into.total_j += p.total_j;
            }
            start = (t_s, acc);
            if let Some(to) = next {
                state = to;
            }
        }
        for p in &mut per_state {
            p.residual_j = p.total_j - p.parts_sum_j();
        }
        // The stride's total is the plant's own knee work state.
        stride.total_j = total_j;
        stride.residual_j = total_j - stride.parts_sum_j();
        KneeEnergyReport { stride, per_state }
    }

    /// Knee power of the robot's inverse dynamics along the reference
    /// (without ground force), `-u3(q_d, q_d', q_d'') q_d3'` (W), at `t_s`.
    fn reference_knee_power_w(&self, t_s: f64, q_ext: &Vector4<f64>) -> f64 {
        let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        self.reference.sample(t_s, &mut q, &mut qd, &mut qdd);
        let u = self.plant.inverse_dynamics(
            &Vector4::from(q),
            &Vector4::from(qd),
            &Vector4::from(qdd),
            q_ext,
        );
        -u[2] * qd[2]
    }

    /// `∫ reference_knee_power_w dt` over `[a, b]` minus the parts inside
    /// `windows` (composite Simpson, panels of at most 0.1 ms).
    fn reference_knee_energy_outside(&self, a: f64, b: f64, windows: &[(f64, f64)]) -> f64 {
        let zero = Vector4::zeros();
        let simpson = |a: f64, b: f64| {
            if b <= a {
                return 0.0;
            }
            let m = (((b - a) / 1e-4).ceil() as usize).max(1) * 2;
            let h = (b - a) / m as f64;
            let mut s =
                self.reference_knee_power_w(a, &zero) + self.reference_knee_power_w(b, &zero);
            for k in 1..m {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                s += w * self.reference_knee_power_w(a + k as f64 * h, &zero);
            }
            s * h / 3.0
        };
        let inside: f64 = windows.iter().map(|&(w0, w1)| simpson(w0.max(a), w1.min(b))).sum();
        simpson(a, b) - inside
    }

    /// Walks the reference on a grid of at most 0.1 ms (an even number of
    /// panels, for Simpson's rule) with the contact model's filter states
    /// integrated along the reference kinematics by RK4 from their steady
    /// state; calls `f(k, panels, t, q_ext, forces)` at every grid point.
    fn walk_reference_contact(
        &self,
        mut f: impl FnMut(usize, usize, f64, &Vector4<f64>, &hiprobot_dynamics::ground::FootForces),
    ) {
        use hiprobot_dynamics::ground::generalized_contact_force;
        let t = self.reference.time_s();
        let (a, b) = (t[0], t[t.len() - 1]);
        let m = (((b - a) / 1e-4).ceil() as usize).max(1) * 2;
        let h = (b - a) / m as f64;
        let kin = |t_s: f64| {
            let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            self.reference.sample(t_s, &mut q, &mut qd, &mut qdd);
            let q = Vector4::from(q);
            let trig = hiprobot_dynamics::kinematics::LegTrig::new(&q);
            hiprobot_dynamics::kinematics::foot_kinematics_from_trig(
                self.plant.params(),
                &q,
                &Vector4::from(qd),
                &trig,
            )
        };
        let filter_rate = |t_s: f64, s: &[f64; 2]| {
            let (foot, _) = kin(t_s);
            let mut d = [0.0; 2];
            self.contact.forces(t_s, &foot, s, &mut d);
            d
        };
        let mut s = [0.0; 2];
        self.contact.initial_state(&kin(a).0, &mut s);
        for k in 0..=m {
            let tk = a + k as f64 * h;
            let (foot, jac) = kin(tk);
            let mut d = [0.0; 2];
            let forces = self.contact.forces(tk, &foot, &s, &mut d);
            f(k, m, tk, &generalized_contact_force(&jac, &forces), &forces);
            if k < m {
                let k1 = filter_rate(tk, &s);
                let s2 = [s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]];
                let k2 = filter_rate(tk + 0.5 * h, &s2);
                let s3 = [s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]];
                let k3 = filter_rate(tk + 0.5 * h, &s3);
                let s4 = [s[0] + h * k3[0], s[1] + h * k3[1]];
                let k4 = filter_rate(tk + h, &s4);
                for i in 0..2 {
                    s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
    }

    /// The robot model's knee energy along the reference, with and without
    /// the ground force (see [`RobotReferenceEnergy`]): Simpson's rule with
    /// panels of at most 0.1 ms on the interpolated reference; the contact
    /// model's force is the one along the reference kinematics (its filter
    /// states integrated by RK4 on the same grid from their steady state).
    pub fn reference_energy_robot(&self) -> RobotReferenceEnergy {
        let (mut without, mut with, mut h) = (0.0, 0.0, 0.0);
        let zero = Vector4::zeros();
        let t = self.reference.time_s();
        self.walk_reference_contact(|k, m, tk, q_ext, _| {
            h = (t[t.len() - 1] - t[0]) / m as f64;
            let w = if k == 0 || k == m {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            without += w * self.reference_knee_power_w(tk, &zero);
            with += w * self.reference_knee_power_w(tk, q_ext);
        });
        RobotReferenceEnergy {
            without_ground_j: without * h / 3.0,
            with_contact_model_j: with * h / 3.0,
        }
    }

    /// The contact model's total vertical force along the reference
    /// kinematics at the reference's sample times (N): what the Chapter IV
    /// fit compares with the measured GRF, here on the plant's foot (heel
    /// offset included).
    pub fn reference_contact_vertical_n(&self) -> Vec<f64> {
        let t = self.reference.time_s();
        let mut out = Vec::with_capacity(t.len());
        let mut next = 0;
        self.walk_reference_contact(|_, _, tk, _, f| {
            while next < t.len() && t[next] <= tk + 1e-9 {
                out.push(f.heel.vertical_n + f.toe.vertical_n);
                next += 1;
            }
        });
        out.resize(t.len(), f64::NAN);
        out
    }
}
