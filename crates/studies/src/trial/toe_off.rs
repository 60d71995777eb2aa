//! One toe-off to toe-off stride of a trial of any length (Chapter V's
//! stride): the record scanned without its markers, then only the part
//! around the stride read.

use super::strides::scan_record;
use super::*;
use crate::chapter5::toe_off_stride;
use crate::events::grf_events;

/// Record read on each side of the toe-off to toe-off stride that
/// [`load_toe_off_stride`] selects (s). Chapter V's set-up takes medians
/// over the frames it sees (the belt surface velocity over the loaded
/// stances, the heel-leveling offset over the mid-stances, the subject's
/// IK dimensions over every frame), so the part read is long enough to hold
/// many strides on each side (about eight at a walking cadence), not just
/// the filter's lead-in. A record no longer than the stride and this margin
/// on each side is read whole, as [`load`] reads it.
pub const TOE_OFF_STRIDE_MARGIN_S: f64 = 10.0;

/// A toe-off to toe-off stride read with the record around it
/// ([`load_toe_off_stride`]).
#[derive(Debug, Clone)]
pub struct ToeOffStridePart {
    /// The part of the record read, checked and gap-filled as [`load`]
    /// does the whole record ([`LoadedTrial::window`] set when it is not
    /// the whole record).
    pub loaded: LoadedTrial,
    /// The stride's number among the part's toe-off to toe-off strides
    /// (from 1); the number to give the set-up that runs on
    /// [`Self::loaded`].
    pub stride_in_part: usize,
    /// The stride's number in the record (from 1), as asked for.
    pub record_stride: usize,
}

/// Reads the `stride`-th (from 1) toe-off to toe-off stride of the trial of
/// `spec` with [`TOE_OFF_STRIDE_MARGIN_S`] of record on each side, so that a
/// Chapter V stride of a trial of any length costs what that part costs. A
/// CSU or `.trc` file is first read without its markers
/// ([`gait_data::readers::scan_trial2d`]: every row checked, the sampling
/// rate and the whole force plate checked, the toe offs found on the whole
/// plate as [`crate::chapter5::stride_from_trial`] finds them); the stride
/// is checked on the whole record ([`toe_off_stride`]: it exists and closes
/// with a stance on the plate), then only its part is read
/// ([`gait_data::readers::read_trial2d_windows`]) and goes through the
/// checks and gap filling of [`load`]. A C3D file, Winter's Appendix A
/// trial and a record no longer than the part are read whole.
///
/// # Errors
/// The reader's and [`load`]'s errors; those of [`toe_off_stride`] on the
/// whole record; [`StudyError::Trial`] when the file changed between the
/// two readings.
///
/// # Example
/// ```
/// use studies::trial::{TrialSpec, load_toe_off_stride};
/// let part = load_toe_off_stride(&TrialSpec::bundled(), 1)?;
/// assert_eq!((part.record_stride, part.stride_in_part), (1, 1));
/// # Ok::<(), studies::StudyError>(())
/// ```
pub fn load_toe_off_stride(
    spec: &TrialSpec,
    stride: usize,
) -> Result<ToeOffStridePart, StudyError> {
    let whole =
        |loaded| Ok(ToeOffStridePart { loaded, stride_in_part: stride, record_stride: stride });
    let Some(scanned) = scan_record(spec)? else { return whole(load(spec)?) };
    let path = &scanned.path;
    let plate = scanned.record.force_plate()?;
    let samples =
        toe_off_stride(path, &scanned.record.time_s, &plate.fy_n, &scanned.events, stride)?;
    let n = scanned.frames();
    let margin = scanned.margin_frames(spec, TOE_OFF_STRIDE_MARGIN_S)?;
    let part = samples.start.saturating_sub(margin)..(samples.end + margin).min(n);
    if part == (0..n) {
        return whole(load(spec)?);
    }
    let loaded = scanned.read_parts(spec, std::slice::from_ref(&part))?.pop().ok_or_else(|| {
        StudyError::Trial {
            path: path.clone(),
            reason: format!("frames {}..{} were not read", part.start, part.end),
        }
    })?;
    // The stride among the part's own toe offs, found on the part's plate
    // as the set-up will find them.
    let part_plate = loaded.trial.force_plate()?;
    let part_events = grf_events(path, &loaded.trial.time_s, &part_plate.fy_n)?;
    let to = part_events.toe_offs();
    let (first, last) = (samples.start - part.start, samples.end - 1 - part.start);
    let stride_in_part = to
        .windows(2)
        .position(|p| p[0].index == first && p[1].index == last)
        .map(|k| k + 1)
        .ok_or_else(|| StudyError::Trial {
            path: path.clone(),
            reason: format!(
                "toe-off to toe-off stride {stride} (frames {}..={}) is not a stride of the record read around it (frames {}..{}): its toe offs differ there",
                samples.start,
                samples.end - 1,
                part.start,
                part.end
            ),
        })?;
    Ok(ToeOffStridePart { loaded, stride_in_part, record_stride: stride })
}
