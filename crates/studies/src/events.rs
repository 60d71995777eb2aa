//! The one gait-event detector of the studies: heel strike and toe off from
//! the vertical ground reaction force, by
//! [`gait_data::events::detect_events`] at [`EVENT_LEVEL_N`] with
//! [`EVENT_HYSTERESIS_N`] of hysteresis.
//!
//! Chapters IV and V find the stride windows with it and Chapter IV times
//! the modelled contact onsets and releases with the same detector, so a
//! measured and a modelled event are found by one rule. Event times are
//! those of a plain 50 N level (linearly interpolated between the two
//! samples around the crossing); the hysteresis only keeps noise of less
//! than ± 20 N around the level from making extra events. The index of an
//! event is the first sample of the new phase.
//!
//! ```
//! use studies::events::grf_events;
//! let t: Vec<f64> = (0..6).map(|i| i as f64 * 0.01).collect();
//! let fy = [0.0, 0.0, 100.0, 600.0, 10.0, 0.0];
//! let ev = grf_events(std::path::Path::new("demo"), &t, &fy)?;
//! assert_eq!(ev.heel_strikes()[0].index, 2);
//! assert!((ev.toe_offs()[0].time_s - (0.03 + 0.01 * 550.0 / 590.0)).abs() < 1e-12);
//! # Ok::<(), studies::StudyError>(())
//! ```

use std::path::Path;

use gait_data::events::{EventConfig, GaitEvents, detect_events};

use crate::StudyError;

pub use gait_data::events::{EVENT_HYSTERESIS_N, EVENT_LEVEL_N};

/// The detector's settings: [`EventConfig::default_50n`], the
/// [`EVENT_LEVEL_N`] level with [`EVENT_HYSTERESIS_N`] hysteresis.
pub fn event_config() -> EventConfig {
    EventConfig::default_50n()
}

/// Heel strikes and toe offs of a vertical force record `fy_n` sampled at
/// `time_s`; `source` names the record in errors.
///
/// # Errors
/// [`StudyError::GaitData`]: lengths differ or a force sample is not finite.
pub fn grf_events(source: &Path, time_s: &[f64], fy_n: &[f64]) -> Result<GaitEvents, StudyError> {
    Ok(detect_events(source, time_s, fy_n, &event_config())?)
}

/// Events labelled in the trial's own files, where a reader keeps them:
/// Winter's Appendix A trial (`winter_A1…` with `winter_A5…` beside it)
/// labels TOR (toe off right) and HCR (heel contact right) per frame, and
/// its single force plate sees only one stance, so these labels, not the
/// force, give its strides. `None` for other trials.
///
/// # Errors
/// [`StudyError::GaitData`] when the A5 table cannot be read.
pub fn labelled_events(
    trial: &gait_data::table::Trial2d,
) -> Result<Option<GaitEvents>, StudyError> {
    use gait_data::events::{GaitEvent, GaitEventKind};
    let name = trial.source.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if !name.starts_with("winter_A1") {
        return Ok(None);
    }
    let a5 = gait_data::readers::winter::read_winter_table(
        &trial.source.with_file_name("winter_A5_reaction_forces_moments.csv"),
    )?;
    let events = a5
        .text("event")?
        .iter()
        .enumerate()
        .filter(|(i, _)| *i < trial.time_s.len())
        .filter_map(|(i, l)| {
            let kind = match l.trim() {
                "TOR" => GaitEventKind::ToeOff,
                "HCR" => GaitEventKind::HeelStrike,
                _ => return None,
            };
            Some(GaitEvent { kind, time_s: trial.time_s[i], index: i })
        })
        .collect();
    Ok(Some(GaitEvents { events }))
}
