//! Gait events from the vertical ground reaction force, and strides.
//!
//! **Detection.** A Schmitt trigger with levels `threshold ± hysteresis`
//! decides the phase (stance when the force has risen to
//! `threshold + hysteresis`, swing when it has fallen to
//! `threshold − hysteresis`); the event is timed at the last crossing of
//! `threshold` itself before the trigger fired, linearly interpolated between
//! the two samples around the crossing. So the event times are those of a
//! plain threshold (the shared data README quotes times at 50 N), while noise
//! of less than ± hysteresis around the threshold cannot produce extra events.
//! A phase change at the very start of the record (the force is already in
//! stance or swing in the first sample) is not an event.
//!
//! **Strides.** [`strides`] pairs consecutive events of one kind: heel strike
//! to heel strike (the usual gait cycle) or toe off to toe off (the thesis'
//! Chapter III–V stride starts at toe off), and records the opposite event
//! inside each stride, hence the stance fraction.
//!
//! **Stride windows.** A stride is the closed window of samples from its
//! starting event to its closing event, both included:
//! [`Stride::samples`] is `start.index ..= end.index`, written as the
//! half-open range `start.index..end.index + 1` so that it slices directly.
//! Each event's index is the first sample of the new phase, so the window's
//! first and last samples are the first samples of two consecutive stances
//! (or swings): it spans `end.index - start.index` sample intervals, the
//! stride's whole duration to within a sample, and a quantity integrated over
//! it (knee work, the capacitor charge of Chapter III) covers one full cycle.
//! Two consecutive strides share their boundary sample. Every study of
//! regen-leg takes a stride's samples through [`Stride::samples`].

use std::ops::Range;
use std::path::Path;

use crate::error::{GaitDataError, Result};

/// Heel strike or toe off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub enum GaitEventKind {
    /// Foot contact begins (vertical force rises through the threshold).
    HeelStrike,
    /// Foot contact ends (vertical force falls through the threshold).
    ToeOff,
}

/// One gait event.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GaitEvent {
    /// Kind of event.
    pub kind: GaitEventKind,
    /// Interpolated time of the threshold crossing (s).
    pub time_s: f64,
    /// First sample after the crossing (the first sample of the new phase).
    pub index: usize,
}

/// Vertical GRF level (N) whose rising crossing is a heel strike and whose
/// falling crossing is a toe off: the level of the event times in the shared
/// data README and of thesis Ch. IV.
pub const EVENT_LEVEL_N: f64 = 50.0;

/// Half-width (N) of the detector's dead band around [`EVENT_LEVEL_N`]:
/// treadmill belt noise in swing is a few N.
pub const EVENT_HYSTERESIS_N: f64 = 20.0;

/// Threshold and hysteresis of the detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventConfig {
    /// Vertical-force threshold (N).
    pub threshold_n: f64,
    /// Half-width of the dead band around the threshold (N), `0 ≤ h < threshold`.
    pub hysteresis_n: f64,
}

impl EventConfig {
    /// [`EVENT_LEVEL_N`] (50 N) threshold with [`EVENT_HYSTERESIS_N`] (±20 N)
    /// hysteresis.
    pub fn default_50n() -> Self {
        Self { threshold_n: EVENT_LEVEL_N, hysteresis_n: EVENT_HYSTERESIS_N }
    }

    fn validate(&self) -> Result<()> {
        if !(self.threshold_n.is_finite() && self.threshold_n > 0.0) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "threshold_n",
                value: self.threshold_n,
                reason: "must be finite and positive".into(),
            });
        }
        if !(self.hysteresis_n >= 0.0 && self.hysteresis_n < self.threshold_n) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "hysteresis_n",
                value: self.hysteresis_n,
                reason: format!("must be in [0, threshold = {})", self.threshold_n),
            });
        }
        Ok(())
    }
}

/// All events of a record, in time order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GaitEvents {
    /// Heel strikes and toe offs, alternating, sorted by time.
    pub events: Vec<GaitEvent>,
}

impl GaitEvents {
    /// Heel strikes only.
    pub fn heel_strikes(&self) -> Vec<GaitEvent> {
        self.of_kind(GaitEventKind::HeelStrike)
    }

    /// Toe offs only.
    pub fn toe_offs(&self) -> Vec<GaitEvent> {
        self.of_kind(GaitEventKind::ToeOff)
    }

    fn of_kind(&self, kind: GaitEventKind) -> Vec<GaitEvent> {
        self.events.iter().filter(|e| e.kind == kind).copied().collect()
    }
}

/// Detect heel strikes and toe offs in a vertical force record.
///
/// `source` names the record in errors.
///
/// # Errors
/// [`GaitDataError::InvalidParameter`] (config),
/// [`GaitDataError::LengthMismatch`], [`GaitDataError::MissingSample`] (a
/// non-finite force sample).
///
/// # Example
/// ```
/// use gait_data::events::{EventConfig, GaitEventKind, detect_events};
/// let t: Vec<f64> = (0..6).map(|i| i as f64 * 0.01).collect();
/// let fy = [0.0, 0.0, 100.0, 600.0, 10.0, 0.0];
/// let ev = detect_events(std::path::Path::new("demo"), &t, &fy, &EventConfig::default_50n())?;
/// assert_eq!(ev.events[0].kind, GaitEventKind::HeelStrike);
/// assert!((ev.events[0].time_s - 0.015).abs() < 1e-12); // 50 N half-way from 0 to 100 N
/// # Ok::<(), gait_data::error::GaitDataError>(())
/// ```
pub fn detect_events(
    source: &Path,
    time_s: &[f64],
    fy_n: &[f64],
    config: &EventConfig,
) -> Result<GaitEvents> {
    config.validate()?;
    if time_s.len() != fy_n.len() {
        return Err(GaitDataError::LengthMismatch {
            what: "vertical force".into(),
            expected: time_s.len(),
            found: fy_n.len(),
        });
    }
    if let Some(i) = fy_n.iter().position(|f| !f.is_finite()) {
        return Err(GaitDataError::MissingSample {
            path: source.to_owned(),
            line: 0,
            column: "vertical force".into(),
            time_s: time_s[i],
        });
    }
    let thr = config.threshold_n;
    let (on, off) = (thr + config.hysteresis_n, thr - config.hysteresis_n);
    #[derive(PartialEq)]
    enum Phase {
        Unknown,
        Stance,
        Swing,
    }
    let mut phase = Phase::Unknown;
    let mut last_up: Option<(f64, usize)> = None;
    let mut last_down: Option<(f64, usize)> = None;
    let mut events = Vec::new();
    for i in 0..fy_n.len() {
        if i > 0 {
            let (f0, f1) = (fy_n[i - 1], fy_n[i]);
            let cross = || {
                let s = (thr - f0) / (f1 - f0);
                time_s[i - 1] + s * (time_s[i] - time_s[i - 1])
            };
            if f0 < thr && f1 >= thr {
                last_up = Some((cross(), i));
            } else if f0 >= thr && f1 < thr {
                last_down = Some((cross(), i));
            }
        }
        let f = fy_n[i];
        if phase != Phase::Stance && f >= on {
            if let Some((t, idx)) = last_up {
                events.push(GaitEvent { kind: GaitEventKind::HeelStrike, time_s: t, index: idx });
            }
            phase = Phase::Stance;
            last_up = None;
        } else if phase != Phase::Swing && f <= off {
            if let Some((t, idx)) = last_down {
                events.push(GaitEvent { kind: GaitEventKind::ToeOff, time_s: t, index: idx });
            }
            phase = Phase::Swing;
            last_down = None;
        }
    }
    Ok(GaitEvents { events })
}

/// Which event starts (and ends) a stride.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum StrideBoundary {
    /// Heel strike to the next heel strike (the gait cycle).
    HeelStrike,
    /// Toe off to the next toe off (the thesis' stride, swing first).
    ToeOff,
}

/// One complete stride between two events of the same kind.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stride {
    /// Starting event.
    pub start: GaitEvent,
    /// Ending event (same kind as `start`).
    pub end: GaitEvent,
    /// The opposite event inside the stride (toe off in a heel-strike
    /// stride, heel strike in a toe-off stride), if there is exactly one.
    pub inner: Option<GaitEvent>,
}

impl Stride {
    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.end.time_s - self.start.time_s
    }

    /// The stride's closed sample window, its closing event's sample
    /// included: `start.index ..= end.index`, as the half-open range
    /// `start.index..end.index + 1` (see the module docs, "Stride windows").
    pub fn samples(&self) -> Range<usize> {
        self.start.index..self.end.index + 1
    }

    /// Fraction of the stride in stance, from the inner event.
    pub fn stance_fraction(&self) -> Option<f64> {
        let inner = self.inner?;
        let before = (inner.time_s - self.start.time_s) / self.duration_s();
        Some(match self.start.kind {
            GaitEventKind::HeelStrike => before,
            GaitEventKind::ToeOff => 1.0 - before,
        })
    }
}

/// Complete strides between consecutive events of the boundary kind.
pub fn strides(events: &GaitEvents, boundary: StrideBoundary) -> Vec<Stride> {
    let (kind, other) = match boundary {
        StrideBoundary::HeelStrike => (GaitEventKind::HeelStrike, GaitEventKind::ToeOff),
        StrideBoundary::ToeOff => (GaitEventKind::ToeOff, GaitEventKind::HeelStrike),
    };
    let ends: Vec<GaitEvent> = events.events.iter().filter(|e| e.kind == kind).copied().collect();
    ends.windows(2)
        .map(|w| {
            let inside: Vec<GaitEvent> = events
                .events
                .iter()
                .filter(|e| e.kind == other && e.time_s > w[0].time_s && e.time_s < w[1].time_s)
                .copied()
                .collect();
            Stride { start: w[0], end: w[1], inner: (inside.len() == 1).then(|| inside[0]) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detect(fy: &[f64], config: &EventConfig) -> GaitEvents {
        let t: Vec<f64> = (0..fy.len()).map(|i| i as f64 * 0.01).collect();
        detect_events(Path::new("mem"), &t, fy, config).unwrap()
    }

    #[test]
    fn hysteresis_suppresses_chatter() {
        // Force wobbles around 50 N by ±10 N before contact, then a clean stance.
        let fy = [0.0, 45.0, 55.0, 45.0, 55.0, 45.0, 200.0, 600.0, 600.0, 10.0, 0.0];
        let plain = detect(&fy, &EventConfig { threshold_n: EVENT_LEVEL_N, hysteresis_n: 0.0 });
        assert!(plain.events.len() > 2, "without hysteresis the wobble gives extra events");
        let ev = detect(&fy, &EventConfig::default_50n());
        assert_eq!(ev.events.len(), 2);
        // HS at the last upward crossing before the 70 N level: between 45 and 200 N at 0.05-0.06 s.
        let hs = ev.events[0];
        assert_eq!((hs.kind, hs.index), (GaitEventKind::HeelStrike, 6));
        assert!((hs.time_s - (0.05 + 0.01 * 5.0 / 155.0)).abs() < 1e-12);
        let to = ev.events[1];
        assert_eq!((to.kind, to.index), (GaitEventKind::ToeOff, 9));
        assert!((to.time_s - (0.08 + 0.01 * 550.0 / 590.0)).abs() < 1e-12);
    }

    #[test]
    fn record_starting_in_stance_has_no_event_at_start() {
        let fy = [600.0, 600.0, 0.0, 0.0, 600.0, 600.0, 0.0, 0.0, 600.0];
        let ev = detect(&fy, &EventConfig::default_50n());
        let kinds: Vec<GaitEventKind> = ev.events.iter().map(|e| e.kind).collect();
        use GaitEventKind::*;
        assert_eq!(kinds, vec![ToeOff, HeelStrike, ToeOff, HeelStrike]);
        let hs = strides(&ev, StrideBoundary::HeelStrike);
        assert_eq!(hs.len(), 1);
        assert_eq!(hs[0].samples(), 4..9);
        // 50 N crossings: HS 0.03 + 0.01/12, TO 0.05 + 0.01*11/12, HS 0.07 + 0.01/12:
        // stance (0.02 + 0.01*10/12) of 0.04 s = 17/24.
        assert!((hs[0].stance_fraction().unwrap() - 17.0 / 24.0).abs() < 1e-12);
        let to = strides(&ev, StrideBoundary::ToeOff);
        assert_eq!(to.len(), 1);
        assert!((to[0].stance_fraction().unwrap() - 17.0 / 24.0).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let t = [0.0, 0.01];
        let p = Path::new("mem");
        let bad = EventConfig { threshold_n: EVENT_LEVEL_N, hysteresis_n: 60.0 };
        assert!(matches!(
            detect_events(p, &t, &[0.0, 1.0], &bad),
            Err(GaitDataError::InvalidParameter { parameter: "hysteresis_n", .. })
        ));
        let c = EventConfig::default_50n();
        assert!(matches!(
            detect_events(p, &t, &[0.0], &c),
            Err(GaitDataError::LengthMismatch { .. })
        ));
        assert!(matches!(
            detect_events(p, &t, &[0.0, f64::NAN], &c),
            Err(GaitDataError::MissingSample { .. })
        ));
    }
}
