//! The five-state gait finite state machine of Thesis §5.3-§5.4 (after Sup,
//! Varol and Goldfarb), with its transitions as data.
//!
//! # States
//! [`GaitState`]: early stance (0), middle stance (1), late stance (2), swing
//! flexion (3), swing extension (4) — the thesis' "State 0..4" of Appendix J.
//!
//! # Signals
//! Every guard reads only what a prosthesis can measure ([`GaitSignals`]):
//! heel and ball-of-foot (toe) loads, the ankle angle and the knee velocity.
//! The conventions are fixed here, and a plant adapter converts its own
//! coordinates into them:
//! - loads in N, compressive (ground pushing up) positive;
//! - ankle angle in the thesis' robot convention: about -90° with the foot
//!   at right angles to the shank, **more negative = more dorsiflexed**
//!   (the thesis: the -100° threshold is met "when the ankle is slightly
//!   dorsiflexed");
//! - knee *flexion* velocity, positive while the knee flexes.
//!
//! # The default table ([`TransitionTable::table_xi`])
//! | from | to | guard | reason |
//! |---|---|---|---|
//! | early stance | middle stance | toe load > 25 N | foot flat: the ball of foot takes load after heel strike |
//! | middle stance | late stance | ankle angle < -100° | the shank has rolled over the foot: centre of mass over the ankle, ankle slightly dorsiflexed (Thesis §5.4) |
//! | late stance | swing flexion | heel load < 25 N and toe load < 25 N | toe off |
//! | swing flexion | swing extension | knee flexion velocity changes from + to - | peak swing flexion |
//! | swing extension | early stance | heel load > 25 N | heel strike |
//!
//! The thresholds are Table XI (ball-of-foot load 25 N, ankle angle -100°,
//! heel load 25 N), set above zero "to avoid premature switching due to any
//! stubbing of the heel or toe". The knee-velocity rule and the minimum time
//! in state are not printed in the thesis (Figure 39 is missing from the
//! text); they follow Sup, Varol and Goldfarb's swing phases. A transition
//! may fire only after the machine has spent at least
//! [`TransitionTable::min_dwell_s`] in its source state (default 40 ms,
//! counted in simulated time): shorter than any phase of normal gait (the
//! shortest, loading response, lasts about 10 % of a 1 s stride) and longer
//! than contact transients, so a guard that flickers around its threshold
//! cannot make the machine bounce. Each state has one exit in the default
//! ring, so a stride visits every state once, in order.
//!
//! # References
//! - F. Sup, H. A. Varol, M. Goldfarb, "Upslope walking with a powered knee
//!   and ankle prosthesis", IEEE TNSRE 19(1), 2011 (Thesis ref. \[45\]).

use crate::error::ControlError;

/// Number of gait states.
pub const STATE_COUNT: usize = 5;

/// Table XI ball-of-foot (toe) load threshold (N).
pub const TOE_LOAD_THRESHOLD_N: f64 = 25.0;
/// Table XI heel load threshold (N).
pub const HEEL_LOAD_THRESHOLD_N: f64 = 25.0;
/// Table XI ankle angle threshold (rad): -100°.
pub const ANKLE_ANGLE_THRESHOLD_RAD: f64 = -100.0 * std::f64::consts::PI / 180.0;
/// Default minimum time in a state before it may be left (s).
pub const DEFAULT_MIN_DWELL_S: f64 = 0.040;

/// A phase of the gait cycle; the discriminant is the thesis' state number.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum GaitState {
    /// State 0: from heel strike to foot flat.
    EarlyStance = 0,
    /// State 1: foot flat until the shank has rolled over the foot.
    MiddleStance = 1,
    /// State 2: push-off until toe off.
    LateStance = 2,
    /// State 3: knee flexing in swing.
    SwingFlexion = 3,
    /// State 4: knee extending in swing until heel strike.
    SwingExtension = 4,
}

impl GaitState {
    /// All states in gait order.
    pub const ALL: [GaitState; STATE_COUNT] = [
        GaitState::EarlyStance,
        GaitState::MiddleStance,
        GaitState::LateStance,
        GaitState::SwingFlexion,
        GaitState::SwingExtension,
    ];

    /// The thesis' state number (0-4).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            GaitState::EarlyStance => "early stance",
            GaitState::MiddleStance => "middle stance",
            GaitState::LateStance => "late stance",
            GaitState::SwingFlexion => "swing flexion",
            GaitState::SwingExtension => "swing extension",
        }
    }
}

/// The measurable quantities the guards read (conventions in the module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaitSignals {
    /// Vertical load on the heel contact point (N, compressive positive).
    pub heel_load_n: f64,
    /// Vertical load on the ball of foot / toe point (N).
    pub toe_load_n: f64,
    /// Ankle angle, thesis convention (rad; ≈ -π/2 neutral, dorsiflexion negative).
    pub ankle_angle_rad: f64,
    /// Knee flexion velocity (rad/s, positive while flexing).
    pub knee_flexion_velocity_rad_per_s: f64,
}

/// One measurable signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Signal {
    /// [`GaitSignals::heel_load_n`].
    HeelLoad,
    /// [`GaitSignals::toe_load_n`].
    ToeLoad,
    /// [`GaitSignals::ankle_angle_rad`].
    AnkleAngle,
    /// [`GaitSignals::knee_flexion_velocity_rad_per_s`].
    KneeFlexionVelocity,
}

impl Signal {
    fn read(self, s: &GaitSignals) -> f64 {
        match self {
            Signal::HeelLoad => s.heel_load_n,
            Signal::ToeLoad => s.toe_load_n,
            Signal::AnkleAngle => s.ankle_angle_rad,
            Signal::KneeFlexionVelocity => s.knee_flexion_velocity_rad_per_s,
        }
    }
}

/// A transition condition.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Guard {
    /// `signal > threshold`.
    Above {
        /// The signal.
        signal: Signal,
        /// Threshold (signal units).
        threshold: f64,
    },
    /// `signal < threshold`.
    Below {
        /// The signal.
        signal: Signal,
        /// Threshold (signal units).
        threshold: f64,
    },
    /// The signal changed sign between the previous and the current sample,
    /// from positive to non-positive (`to_positive = false`) or from negative
    /// to non-negative (`to_positive = true`).
    SignChange {
        /// The signal.
        signal: Signal,
        /// Direction of the change.
        to_positive: bool,
    },
    /// Every guard holds.
    All(Vec<Guard>),
    /// At least one guard holds.
    Any(Vec<Guard>),
}

impl Guard {
    /// Whether the guard holds for the current sample `now` (and the
    /// previous one `before`, used by [`Guard::SignChange`]).
    pub fn holds(&self, before: Option<&GaitSignals>, now: &GaitSignals) -> bool {
        match self {
            Guard::Above { signal, threshold } => signal.read(now) > *threshold,
            Guard::Below { signal, threshold } => signal.read(now) < *threshold,
            Guard::SignChange { signal, to_positive } => before.is_some_and(|b| {
                let (x0, x1) = (signal.read(b), signal.read(now));
                if *to_positive { x0 < 0.0 && x1 >= 0.0 } else { x0 > 0.0 && x1 <= 0.0 }
            }),
            Guard::All(gs) => gs.iter().all(|g| g.holds(before, now)),
            Guard::Any(gs) => gs.iter().any(|g| g.holds(before, now)),
        }
    }
}

/// One row of the transition table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transition {
    /// Source state.
    pub from: GaitState,
    /// Target state.
    pub to: GaitState,
    /// Condition.
    pub guard: Guard,
    /// Why this rule (for documentation and reports).
    pub reason: String,
}

/// The transition table and the minimum time in state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TransitionTable {
    transitions: Vec<Transition>,
    min_dwell_s: f64,
}

impl TransitionTable {
    /// A table from rows; rows are tried in order, the first whose guard holds
    /// fires.
    ///
    /// # Errors
    /// [`ControlError::InvalidStateMachine`] if a state has no exit or a row is
    /// a self-loop; [`ControlError::InvalidParameter`] for a negative or
    /// non-finite dwell time or threshold.
    pub fn new(transitions: Vec<Transition>, min_dwell_s: f64) -> Result<Self, ControlError> {
        if !(min_dwell_s.is_finite() && min_dwell_s >= 0.0) {
            return Err(ControlError::InvalidParameter {
                parameter: "min_dwell_s".into(),
                value: min_dwell_s,
                reason: "must be finite and >= 0",
            });
        }
        for s in GaitState::ALL {
            if !transitions.iter().any(|t| t.from == s) {
                return Err(ControlError::InvalidStateMachine {
                    reason: format!("state `{}` has no exit", s.name()),
                });
            }
        }
        if let Some(t) = transitions.iter().find(|t| t.from == t.to) {
            return Err(ControlError::InvalidStateMachine {
                reason: format!("self-loop on `{}`", t.from.name()),
            });
        }
        fn check(g: &Guard) -> Result<(), ControlError> {
            match g {
                Guard::Above { threshold, .. } | Guard::Below { threshold, .. }
                    if !threshold.is_finite() =>
                {
                    Err(ControlError::InvalidParameter {
                        parameter: "threshold".into(),
                        value: *threshold,
                        reason: "must be finite",
                    })
                }
                Guard::All(gs) | Guard::Any(gs) => gs.iter().try_for_each(check),
                _ => Ok(()),
            }
        }
        transitions.iter().try_for_each(|t| check(&t.guard))?;
        Ok(Self { transitions, min_dwell_s })
    }

    /// The default ring of the module docs with Table XI thresholds and a
    /// 40 ms minimum dwell.
    ///
    /// # Example
    /// ```
    /// use controllers::fsm::{GaitState, TransitionTable};
    /// let table = TransitionTable::table_xi();
    /// assert_eq!(table.transitions().len(), 5);
    /// assert_eq!(table.transitions()[0].from, GaitState::EarlyStance);
    /// ```
    pub fn table_xi() -> Self {
        Self::with_thresholds(
            HEEL_LOAD_THRESHOLD_N,
            TOE_LOAD_THRESHOLD_N,
            ANKLE_ANGLE_THRESHOLD_RAD,
            DEFAULT_MIN_DWELL_S,
        )
        .expect("Table XI defaults are valid")
    }

    /// The default ring with other thresholds.
    ///
    /// # Errors
    /// As [`TransitionTable::new`].
    pub fn with_thresholds(
        heel_load_n: f64,
        toe_load_n: f64,
        ankle_angle_rad: f64,
        min_dwell_s: f64,
    ) -> Result<Self, ControlError> {
        use GaitState::*;
        let rows = vec![
            Transition {
                from: EarlyStance,
                to: MiddleStance,
                guard: Guard::Above { signal: Signal::ToeLoad, threshold: toe_load_n },
                reason: "foot flat: the ball of foot takes load after heel strike".into(),
            },
            Transition {
                from: MiddleStance,
                to: LateStance,
                guard: Guard::Below { signal: Signal::AnkleAngle, threshold: ankle_angle_rad },
                reason: "shank rolled over the foot: centre of mass over the ankle, ankle slightly dorsiflexed"
                    .into(),
            },
            Transition {
                from: LateStance,
                to: SwingFlexion,
                guard: Guard::All(vec![
                    Guard::Below { signal: Signal::HeelLoad, threshold: heel_load_n },
                    Guard::Below { signal: Signal::ToeLoad, threshold: toe_load_n },
                ]),
                reason: "toe off: neither heel nor ball of foot carries load".into(),
            },
            Transition {
                from: SwingFlexion,
                to: SwingExtension,
                guard: Guard::SignChange { signal: Signal::KneeFlexionVelocity, to_positive: false },
                reason: "peak swing flexion: the knee stops flexing and starts extending".into(),
            },
            Transition {
                from: SwingExtension,
                to: EarlyStance,
                guard: Guard::Above { signal: Signal::HeelLoad, threshold: heel_load_n },
                reason: "heel strike".into(),
            },
        ];
        Self::new(rows, min_dwell_s)
    }

    /// The rows.
    pub fn transitions(&self) -> &[Transition] {
        &self.transitions
    }

    /// Minimum time in a state before a transition may fire (s).
    pub fn min_dwell_s(&self) -> f64 {
        self.min_dwell_s
    }

    /// The state matching one sample, for starting a machine mid-stride
    /// (the thesis initialized by hand): unloaded -> swing flexion if the
    /// knee flexes, else swing extension; heel only -> early stance; ball of
    /// foot loaded -> late stance if the ankle is past the ankle threshold of
    /// the middle -> late stance row, else middle stance.
    pub fn classify(&self, s: &GaitSignals) -> GaitState {
        let heel = s.heel_load_n > HEEL_LOAD_THRESHOLD_N;
        let toe = s.toe_load_n > TOE_LOAD_THRESHOLD_N;
        let ankle_past = self
            .transitions
            .iter()
            .find(|t| t.from == GaitState::MiddleStance)
            .is_some_and(|t| t.guard.holds(None, s));
        match (heel, toe) {
            (false, false) if s.knee_flexion_velocity_rad_per_s > 0.0 => GaitState::SwingFlexion,
            (false, false) => GaitState::SwingExtension,
            (true, false) => GaitState::EarlyStance,
            (_, true) if ankle_past => GaitState::LateStance,
            (_, true) => GaitState::MiddleStance,
        }
    }
}

/// A running state machine.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitStateMachine {
    table: TransitionTable,
    state: GaitState,
    entered_at_s: f64,
    previous: Option<GaitSignals>,
    switches: Vec<(f64, GaitState)>,
}

impl GaitStateMachine {
    /// A machine in `initial` state at time `t0_s`.
    pub fn new(table: TransitionTable, initial: GaitState, t0_s: f64) -> Self {
        Self {
            table,
            state: initial,
            entered_at_s: t0_s,
            previous: None,
            switches: vec![(t0_s, initial)],
        }
    }

    /// The current state.
    pub fn state(&self) -> GaitState {
        self.state
    }

    /// Every `(time, state entered)`, starting with the initial state.
    pub fn switches(&self) -> &[(f64, GaitState)] {
        &self.switches
    }

    /// Feeds one sample at time `t_s` (non-decreasing) and returns the state
    /// after it. At most one transition fires per sample.
    pub fn update(&mut self, t_s: f64, signals: &GaitSignals) -> GaitState {
        if let Some(to) = self.firing(t_s, signals) {
            self.state = to;
            self.entered_at_s = t_s;
            self.switches.push((t_s, to));
        }
        self.previous = Some(*signals);
        self.state
    }

    /// Whether [`GaitStateMachine::update`] with this sample would switch
    /// (the machine is not changed).
    pub fn would_switch(&self, t_s: f64, signals: &GaitSignals) -> bool {
        self.firing(t_s, signals).is_some()
    }

    /// The earliest time the current state may be left (s): entry time plus
    /// the minimum dwell, rounded up so that a sample at it has dwelt.
    pub fn dwell_ends_at_s(&self) -> f64 {
        let mut t = self.entered_at_s + self.table.min_dwell_s;
        while t - self.entered_at_s < self.table.min_dwell_s {
            t = t.next_up();
        }
        t
    }

    /// The state a sample at `t_s` would switch to, if any.
    fn firing(&self, t_s: f64, signals: &GaitSignals) -> Option<GaitState> {
        let dwelt = t_s - self.entered_at_s >= self.table.min_dwell_s;
        if !dwelt {
            return None;
        }
        let before = self.previous.as_ref();
        self.table
            .transitions
            .iter()
            .find(|r| r.from == self.state && r.guard.holds(before, signals))
            .map(|r| r.to)
    }
}

#[cfg(test)]
mod tests {
    //! Synthetic strides: piecewise signals shaped like a 1.2 s stride
    //! (heel strike at 0, foot flat at 0.08 s, heel off at 0.45 s, toe off at
    //! 0.72 s, peak swing flexion at 0.88 s), with ±30 N and ±0.5 rad/s ripple
    //! at 500 Hz around the thresholds to provoke chattering.
    use super::*;

    const STRIDE_S: f64 = 1.2;

    fn signals(t: f64, ripple: bool) -> GaitSignals {
        let p = t.rem_euclid(STRIDE_S);
        let wobble = if ripple { (2.0 * std::f64::consts::PI * 500.0 * t).sin() } else { 0.0 };
        let heel = if p < 0.40 {
            400.0 * (p / 0.02).min(1.0)
        } else if p < 0.45 {
            400.0 * (0.45 - p) / 0.05
        } else {
            0.0
        };
        let toe = if (0.06..0.62).contains(&p) {
            500.0 * ((p - 0.06) / 0.03).min(1.0)
        } else if (0.62..0.72).contains(&p) {
            500.0 * (0.72 - p) / 0.10
        } else {
            0.0
        };
        // Ankle rolls from -85° at foot flat to -110° before toe off, then back.
        let ankle_deg = if p < 0.08 {
            -85.0
        } else if p < 0.6 {
            -85.0 - 25.0 * (p - 0.08) / 0.52
        } else if p < 0.72 {
            -110.0 + 20.0 * (p - 0.6) / 0.12
        } else {
            -90.0
        };
        // Knee flexion velocity: a stance flexion/extension wave, flexion from
        // heel off to peak swing flexion at 0.88 s, then extension; with a
        // 5 ms sensor glitch just after toe off.
        let pi = std::f64::consts::PI;
        let knee = if p < 0.45 {
            0.5 * (2.0 * pi * p / 0.45).sin()
        } else if p < 0.88 {
            4.0 * (pi * (p - 0.45) / 0.43).sin()
        } else {
            -4.0 * (pi * (p - 0.88) / 0.32).sin()
        };
        let knee = if ripple && (0.725..0.730).contains(&p) { -1.0 } else { knee };
        GaitSignals {
            heel_load_n: (heel + 30.0 * wobble * f64::from(u8::from(heel > 0.0))).max(0.0),
            toe_load_n: (toe + 30.0 * wobble * f64::from(u8::from(toe > 0.0))).max(0.0),
            ankle_angle_rad: ankle_deg.to_radians(),
            knee_flexion_velocity_rad_per_s: knee + 0.5 * wobble,
        }
    }

    #[track_caller]
    fn check_strides(ripple: bool, step_s: f64) {
        let table = TransitionTable::table_xi();
        let first = signals(0.01, ripple);
        let initial = table.classify(&first);
        assert_eq!(initial, GaitState::EarlyStance);
        let mut fsm = GaitStateMachine::new(table, initial, 0.01);
        let n = ((3.0 * STRIDE_S - 0.05) / step_s) as usize;
        for k in 1..n {
            let t = 0.01 + k as f64 * step_s;
            fsm.update(t, &signals(t, ripple));
        }
        let states: Vec<usize> = fsm.switches().iter().map(|(_, s)| s.index()).collect();
        // Three strides: 0 1 2 3 4 0 1 2 3 4 0 1 2 3 4 (and the last may be cut).
        let expected: Vec<usize> = (0..states.len()).map(|i| i % 5).collect();
        assert_eq!(states, expected, "visits out of order: {:?}", fsm.switches());
        assert!(states.len() >= 15, "only {} switches in 3 strides", states.len());
        // Once per stride: each state entered 3 times within 3 strides.
        for s in 0..5 {
            assert_eq!(
                states.iter().filter(|&&x| x == s).count(),
                3,
                "state {s}: {:?}",
                fsm.switches()
            );
        }
        // No chattering: every dwell at least the minimum.
        for w in fsm.switches().windows(2) {
            assert!(w[1].0 - w[0].0 >= DEFAULT_MIN_DWELL_S - 1e-12);
        }
        // Switch times near the designed events (within 2 samples + ripple slack).
        let events = [0.0, 0.06, 0.392, 0.715, 0.88];
        for (i, (t, s)) in fsm.switches().iter().enumerate().skip(1).take(9) {
            let stride = (i / 5) as f64;
            let designed = stride * STRIDE_S + events[s.index()];
            assert!(
                (t - designed).abs() < 0.03,
                "state {} entered at {t}, expected ~{designed}",
                s.name()
            );
        }
    }

    #[test]
    fn clean_signals_visit_every_state_once_per_stride() {
        check_strides(false, 1e-3);
    }

    #[test]
    fn rippling_signals_do_not_chatter() {
        check_strides(true, 1e-4);
    }

    #[test]
    fn would_switch_predicts_update_and_the_dwell_end_has_dwelt() {
        // Rippling stride sampled at 0.1 ms: before every update,
        // would_switch says whether it switches, without changing anything;
        // a sample at dwell_ends_at_s has dwelt, one an ulp earlier has not.
        let table = TransitionTable::table_xi();
        let mut fsm = GaitStateMachine::new(table, GaitState::EarlyStance, 0.01);
        let mut predicted = 0;
        for k in 1..24_000 {
            let t = 0.01 + k as f64 * 1e-4;
            let s = signals(t, true);
            let copy = fsm.clone();
            let would = fsm.would_switch(t, &s);
            assert_eq!(fsm, copy, "would_switch changed the machine");
            let before = fsm.state();
            assert_eq!(fsm.update(t, &s) != before, would, "t = {t}");
            predicted += usize::from(would);
            let end = fsm.dwell_ends_at_s();
            let entered = fsm.switches().last().unwrap().0;
            assert!(end - entered >= DEFAULT_MIN_DWELL_S);
            assert!(end.next_down() - entered < DEFAULT_MIN_DWELL_S);
        }
        assert!(predicted >= 10, "{predicted} switches");
    }

    #[test]
    fn without_dwell_time_ripple_breaks_the_order() {
        // The dwell time is what protects the machine: with 0 s, the knee
        // velocity glitch just after toe off ends swing flexion at once.
        let table =
            TransitionTable::with_thresholds(25.0, 25.0, ANKLE_ANGLE_THRESHOLD_RAD, 0.0).unwrap();
        let mut fsm = GaitStateMachine::new(table, GaitState::EarlyStance, 0.0);
        for k in 1..12_000 {
            let t = k as f64 * 1e-4;
            fsm.update(t, &signals(t, true));
        }
        let entered_swing_ext = fsm
            .switches()
            .iter()
            .find(|(_, s)| *s == GaitState::SwingExtension)
            .map(|(t, _)| *t)
            .unwrap();
        assert!(entered_swing_ext < 0.8, "swing extension at {entered_swing_ext}");
    }

    #[test]
    fn classify_covers_each_phase() {
        let table = TransitionTable::table_xi();
        let mut s = signals(0.3, false);
        assert_eq!(table.classify(&s), GaitState::MiddleStance);
        s.ankle_angle_rad = (-105.0f64).to_radians();
        assert_eq!(table.classify(&s), GaitState::LateStance);
        assert_eq!(table.classify(&signals(0.8, false)), GaitState::SwingFlexion);
        assert_eq!(table.classify(&signals(1.0, false)), GaitState::SwingExtension);
    }

    #[test]
    fn invalid_tables_are_rejected() {
        let mut rows = TransitionTable::table_xi().transitions().to_vec();
        rows.pop();
        assert!(matches!(
            TransitionTable::new(rows.clone(), 0.04),
            Err(ControlError::InvalidStateMachine { .. })
        ));
        rows.push(Transition {
            from: GaitState::SwingExtension,
            to: GaitState::SwingExtension,
            guard: Guard::Above { signal: Signal::HeelLoad, threshold: 1.0 },
            reason: String::new(),
        });
        assert!(matches!(
            TransitionTable::new(rows, 0.04),
            Err(ControlError::InvalidStateMachine { .. })
        ));
        assert!(matches!(
            TransitionTable::with_thresholds(25.0, f64::NAN, -1.0, 0.04),
            Err(ControlError::InvalidParameter { .. })
        ));
        assert!(matches!(
            TransitionTable::with_thresholds(25.0, 25.0, -1.0, -0.1),
            Err(ControlError::InvalidParameter { .. })
        ));
    }
}
