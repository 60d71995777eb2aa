//! Selected strides of a trial of any length: the record scanned without
//! its markers, then only the parts around the asked-for strides read.

use super::*;
use gait_data::table::Trial2d;

/// Time read on each side of a stride selected by [`load_strides`] (s), at
/// least one stride's length: the record around a stride that its
/// processing sees. The 6 Hz inverse-dynamics filter of the knee stride
/// forgets the part's edges within it (a second-order Butterworth, run
/// forward and back, decays as exp(-26 t/s)), the contact fit's 0.3 s
/// filter lead-in and the next toe off of a toe-off stride lie inside it,
/// and the not-a-knot spline that fills a short gap sees the same
/// neighbours. What still depends on the frames read: the segments'
/// inertias of the inverse dynamics (from their mean length, `leg2d`'s
/// model) and the subject dimensions of the IK (medians over the frames).
pub const STRIDE_WINDOW_MARGIN_S: f64 = 2.0;

/// The heel-strike strides a study asked for ([`load_strides`]), each in
/// the part of the record read around it.
#[derive(Debug, Clone)]
pub struct SelectedStrides {
    /// The parts of the record read: each selected stride with
    /// [`STRIDE_WINDOW_MARGIN_S`] on each side, overlapping parts merged;
    /// each read, checked and gap-filled as [`load`] does the whole record,
    /// with [`LoadedTrial::window`] set.
    pub windows: Vec<LoadedTrial>,
    /// The selected strides, in the record's order.
    pub strides: Vec<SelectedStride>,
    /// The record's gait events (record frames), from its whole force plate.
    pub events: GaitEvents,
    /// Frames of the whole record.
    pub record_frames: usize,
}

/// One stride of [`SelectedStrides`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectedStride {
    /// Its number among the record's heel-strike strides (from 1).
    pub number: usize,
    /// Index of its part in [`SelectedStrides::windows`].
    pub window: usize,
    /// The stride at the frames of its part.
    pub stride: Stride,
    /// The stride at the record's frames.
    pub record_stride: Stride,
}

/// `e` moved by `-by` frames.
pub(super) fn shift_event(e: GaitEvent, by: usize) -> GaitEvent {
    GaitEvent { index: e.index - by, ..e }
}

/// `s` moved by `-by` frames.
pub(super) fn shift_stride(s: Stride, by: usize) -> Stride {
    Stride {
        start: shift_event(s.start, by),
        end: shift_event(s.end, by),
        inner: s.inner.map(|e| shift_event(e, by)),
    }
}

/// A CSU or `.trc` record read without its markers
/// ([`gait_data::readers::scan_trial2d`]), with its sampling rate and force
/// plate checked and its gait events found on the whole plate.
pub struct ScannedRecord {
    /// The trial file.
    pub path: PathBuf,
    /// Time, file line and force plate of every frame.
    pub record: Trial2d,
    /// The record's events (record frames).
    pub events: GaitEvents,
}

/// The record of `spec` scanned ([`ScannedRecord`]); `None` for a file a
/// study reads whole: a C3D file, Winter's Appendix A trial, a format
/// without a scanning reader, a record without force plate.
///
/// # Errors
/// The options' and reader's errors, the sampling-rate and force-plate
/// checks, the event detection's.
pub fn scan_record(spec: &TrialSpec) -> Result<Option<ScannedRecord>, StudyError> {
    spec.validate()?;
    let path = spec.resolved_path();
    let winter =
        path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("winter_A1"));
    if is_c3d(&path) || winter {
        return Ok(None);
    }
    refuse_c3d_options(spec, &path)?;
    let Some(record) = gait_data::readers::scan_trial2d(&path, spec.body_mass_kg)? else {
        return Ok(None);
    };
    gait_data::plausibility::check_sampling_rate(&record)?;
    gait_data::plausibility::check_force_plate(&record)?;
    let Some(fp) = record.force_plate.as_ref() else { return Ok(None) };
    let events = detect_events(&path, &record.time_s, &fp.fy_n, &EventConfig::default_50n())?;
    Ok(Some(ScannedRecord { path, record, events }))
}

impl ScannedRecord {
    /// Frames of the record.
    pub fn frames(&self) -> usize {
        self.record.len()
    }

    /// Frames read on each side of a part: `seconds` at the record's rate,
    /// and more than a fillable gap.
    pub(super) fn margin_frames(
        &self,
        spec: &TrialSpec,
        seconds: f64,
    ) -> Result<usize, StudyError> {
        let rate = 1.0 / self.record.median_step_s()?;
        Ok(((seconds * rate).ceil() as usize).max(spec.max_gap_frames + 1))
    }

    /// The record's frames `parts` (sorted, disjoint, non-empty) read a
    /// second time, with their markers, each checked and gap-filled as
    /// [`load`] does the whole record, with [`LoadedTrial::window`] set.
    ///
    /// # Errors
    /// The reader's and [`load`]'s errors; [`StudyError::Trial`] when the
    /// frames read differ from the first reading (the file changed).
    pub(super) fn read_parts(
        &self,
        spec: &TrialSpec,
        parts: &[Range<usize>],
    ) -> Result<Vec<LoadedTrial>, StudyError> {
        let path = &self.path;
        let trials = gait_data::readers::read_trial2d_windows(path, spec.body_mass_kg, parts)?;
        if trials.len() != parts.len() {
            return Err(StudyError::Trial {
                path: path.clone(),
                reason: format!(
                    "{} of {} parts of the record were read",
                    trials.len(),
                    parts.len()
                ),
            });
        }
        let mut out = Vec::with_capacity(parts.len());
        for (w, trial) in parts.iter().zip(trials) {
            if trial.time_s[..] != self.record.time_s[w.clone()] {
                return Err(StudyError::Trial {
                    path: path.clone(),
                    reason: format!(
                        "frames {}..{} read a second time differ from the first reading: the file changed while it was read",
                        w.start, w.end
                    ),
                });
            }
            let names = leg_marker_names(spec, &trial)?;
            let window = record_window(&self.events, w.clone(), self.frames());
            out.push(finish_load(
                spec,
                path.clone(),
                trial,
                None,
                Vec::new(),
                names,
                Some(window),
            )?);
        }
        Ok(out)
    }
}

/// Reads only the heel-strike strides `numbers` (from 1, the record's
/// numbering) of the trial of `spec`, each with [`STRIDE_WINDOW_MARGIN_S`]
/// of record on each side, so that a trial of any length costs what its
/// selected strides cost. A CSU or `.trc` file is first read without its
/// markers ([`gait_data::readers::scan_trial2d`]: every row checked; the
/// sampling rate and the force plate of the whole record checked, its
/// events detected on the whole plate, [`gait_events`]), then only the
/// selected parts' rows are read
/// ([`gait_data::readers::read_trial2d_windows`]) and each part goes
/// through the checks and the gap filling of [`load`] (the marker checks
/// and warnings, then, cover the parts read). A C3D file or Winter's
/// Appendix A trial is read whole.
///
/// # Errors
/// The reader's and [`load`]'s errors; [`StudyError::Option`] naming
/// `--strides` for an empty selection, a trial without force plate, a
/// stride number the record does not have, or a stride left out for a
/// marker gap (with the reason).
///
/// # Example
/// ```
/// use studies::trial::{TrialSpec, load_strides};
/// let selected = load_strides(&TrialSpec::bundled(), &[2])?;
/// let s = &selected.strides[0];
/// assert_eq!(s.number, 2);
/// let part = &selected.windows[s.window];
/// assert_eq!(part.first_frame() + s.stride.start.index, s.record_stride.start.index);
/// # Ok::<(), studies::StudyError>(())
/// ```
pub fn load_strides(spec: &TrialSpec, numbers: &[usize]) -> Result<SelectedStrides, StudyError> {
    load_strides_keeping(spec, numbers, Excluded::Refuse, None).map(|(selected, _)| selected)
}

/// [`load_strides`] for a block of a whole-record run: a stride left out
/// for a marker gap is not an error but a [`Diagnostic`] (the one
/// [`usable_strides`] gives, with the record's stride number), and the
/// other strides of the block are kept. A block may so keep no stride.
///
/// # Errors
/// As [`load_strides`], but for the strides left out.
pub fn load_stride_block(
    spec: &TrialSpec,
    numbers: &[usize],
) -> Result<(SelectedStrides, Vec<Diagnostic>), StudyError> {
    load_strides_keeping(spec, numbers, Excluded::Report, None)
}

impl ScannedRecord {
    /// [`load_stride_block`] on this record, scanned once for every block
    /// of a run (`spec` is the trial it was scanned from).
    ///
    /// # Errors
    /// As [`load_stride_block`].
    pub fn load_stride_block(
        &self,
        spec: &TrialSpec,
        numbers: &[usize],
    ) -> Result<(SelectedStrides, Vec<Diagnostic>), StudyError> {
        load_strides_keeping(spec, numbers, Excluded::Report, Some(self))
    }
}

/// The number of heel-strike strides of the trial of `spec`, from its
/// force plate, for a CSU or `.trc` file read without its markers
/// ([`gait_data::readers::scan_trial2d`]); `None` for a file read whole (a
/// C3D file, Winter's Appendix A trial) or a record without force plate.
///
/// # Errors
/// The reader's errors, the sampling-rate and force-plate checks, and the
/// event detection's.
pub fn heel_strike_strides_of_record(spec: &TrialSpec) -> Result<Option<usize>, StudyError> {
    Ok(scan_record(spec)?.map(|r| strides(&r.events, StrideBoundary::HeelStrike).len()))
}

/// Heel-strike strides read from the record's start when no stride is
/// named ([`load_heel_strike_stride`] with `None`): the first usable one is
/// looked for among them.
pub const FIRST_STRIDES_READ: usize = 8;

/// The part of the trial of `spec` around its heel-strike stride `stride`
/// (from 1, the record's numbering), [`STRIDE_WINDOW_MARGIN_S`] on each
/// side, for a study of one stride on a trial of any length (Chapter III's
/// knee stride); with `None` the record's start through its first
/// [`FIRST_STRIDES_READ`] strides. A CSU or `.trc` file is first read
/// without its markers (events from its whole force plate, as
/// [`load_strides`] finds them), then only the part; a C3D file, Winter's
/// Appendix A trial, a record without force plate and a record no longer
/// than the part are read whole ([`load`]). A stride number the record
/// lacks reads the part around its last stride, so that the study names
/// the record's count.
///
/// # Errors
/// The reader's and [`load`]'s errors.
pub fn load_heel_strike_stride(
    spec: &TrialSpec,
    stride: Option<usize>,
) -> Result<LoadedTrial, StudyError> {
    let Some(scanned) = scan_record(spec)? else { return load(spec) };
    let all = strides(&scanned.events, StrideBoundary::HeelStrike);
    if all.is_empty() {
        return load(spec);
    }
    let n = scanned.frames();
    let margin = scanned.margin_frames(spec, STRIDE_WINDOW_MARGIN_S)?;
    let part = match stride {
        Some(k) => {
            let w = all[k.clamp(1, all.len()) - 1].samples();
            let m = margin.max(w.len());
            w.start.saturating_sub(m)..(w.end + m).min(n)
        }
        None => 0..(all[FIRST_STRIDES_READ.min(all.len()) - 1].samples().end + margin).min(n),
    };
    if part == (0..n) {
        return load(spec);
    }
    let mut parts = scanned.read_parts(spec, std::slice::from_ref(&part))?;
    parts.pop().ok_or_else(|| StudyError::Trial {
        path: scanned.path.clone(),
        reason: format!("frames {}..{} were not read", part.start, part.end),
    })
}

/// What [`select`] does with a selected stride left out for a marker gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Excluded {
    /// An `--strides` error naming it.
    Refuse,
    /// A diagnostic; the stride is dropped.
    Report,
}

/// [`load_strides`] with what to do with a stride left out, on `scanned`
/// when the record was scanned already.
fn load_strides_keeping(
    spec: &TrialSpec,
    numbers: &[usize],
    excluded: Excluded,
    scanned: Option<&ScannedRecord>,
) -> Result<(SelectedStrides, Vec<Diagnostic>), StudyError> {
    spec.validate()?;
    let bad = |reason: String| StudyError::Option { option: "--strides", reason };
    if numbers.is_empty() {
        return Err(bad("names no stride".into()));
    }
    let no_plate = || bad("the trial has no force plate, so no strides to select".into());
    let mut numbers = numbers.to_vec();
    numbers.sort_unstable();
    numbers.dedup();
    let scanned_here;
    let scanned = match scanned {
        Some(r) => Some(r),
        None => {
            scanned_here = scan_record(spec)?;
            scanned_here.as_ref()
        }
    };
    let Some(scanned) = scanned else {
        // Read whole: one part, the record.
        let mut loaded = load(spec)?;
        let events = gait_events(&loaded)?.ok_or_else(no_plate)?;
        let n = loaded.trial.len();
        let windows = [Range { start: 0, end: n }];
        check_numbers(&events, &numbers, &bad)?;
        loaded.window = Some(record_window(&events, 0..n, n));
        return select(vec![loaded], &windows, events, n, &numbers, &bad, excluded);
    };
    let all = check_numbers(&scanned.events, &numbers, &bad)?;
    let n = scanned.frames();
    let margin = scanned.margin_frames(spec, STRIDE_WINDOW_MARGIN_S)?;
    let mut windows: Vec<Range<usize>> = Vec::new();
    for &k in &numbers {
        let w = all[k - 1].samples();
        let m = margin.max(w.len());
        let part = w.start.saturating_sub(m)..(w.end + m).min(n);
        match windows.last_mut() {
            Some(last) if part.start <= last.end => last.end = last.end.max(part.end),
            _ => windows.push(part),
        }
    }
    let parts = scanned.read_parts(spec, &windows)?;
    select(parts, &windows, scanned.events.clone(), n, &numbers, &bad, excluded)
}

/// The record's heel-strike strides, with every number of `numbers` one of
/// them.
pub(super) fn check_numbers(
    events: &GaitEvents,
    numbers: &[usize],
    bad: &dyn Fn(String) -> StudyError,
) -> Result<Vec<Stride>, StudyError> {
    let all = strides(events, StrideBoundary::HeelStrike);
    if let Some(k) = numbers.iter().find(|&&k| k == 0 || k > all.len()) {
        return Err(bad(format!(
            "stride {k}: the trial has {} heel-strike strides (counted from 1)",
            all.len()
        )));
    }
    Ok(all)
}

/// Where the frames `w` sit in a record of `n` frames with `events`.
pub(super) fn record_window(events: &GaitEvents, w: Range<usize>, n: usize) -> RecordWindow {
    let before = |kind: GaitEventKind| {
        events.events.iter().filter(|e| e.kind == kind && e.index < w.start).count()
    };
    RecordWindow {
        first_frame: w.start,
        record_frames: n,
        events: GaitEvents {
            events: events
                .events
                .iter()
                .filter(|e| w.contains(&e.index))
                .map(|e| shift_event(*e, w.start))
                .collect(),
        },
        heel_strikes_before: before(GaitEventKind::HeelStrike),
        toe_offs_before: before(GaitEventKind::ToeOff),
        record_heel_strike_strides: strides(events, StrideBoundary::HeelStrike).len(),
    }
}

/// The selected strides in their parts, each kept by [`usable_strides`]
/// (or the `--strides` error naming why it was left out).
pub(super) fn select(
    parts: Vec<LoadedTrial>,
    windows: &[Range<usize>],
    events: GaitEvents,
    record_frames: usize,
    numbers: &[usize],
    bad: &dyn Fn(String) -> StudyError,
    excluded_strides: Excluded,
) -> Result<(SelectedStrides, Vec<Diagnostic>), StudyError> {
    let all = strides(&events, StrideBoundary::HeelStrike);
    let mut chosen = Vec::with_capacity(numbers.len());
    let mut left_out = Vec::new();
    for &k in numbers {
        let record_stride = all[k - 1];
        let window = windows
            .iter()
            .position(|w| w.start <= record_stride.start.index && record_stride.end.index < w.end)
            .ok_or_else(|| bad(format!("stride {k}: in no part of the record read")))?;
        let part = &parts[window];
        let stride = shift_stride(record_stride, windows[window].start);
        let part_events =
            gait_events(part)?.ok_or_else(|| bad(format!("stride {k}: no events")))?;
        let (kept, excluded) = usable_strides(part, &part_events);
        if !kept.contains(&stride) {
            let diagnostic = excluded.iter().find(|d| d.message.contains(&format!("stride {k} (")));
            if excluded_strides == Excluded::Report {
                left_out.push(diagnostic.cloned().unwrap_or_else(|| {
                    Diagnostic::new(
                        Severity::Excluded,
                        "stride_excluded_gap",
                        format!("stride {k}: left out for a marker gap"),
                    )
                }));
                continue;
            }
            let why = diagnostic
                .map_or_else(|| "left out for a marker gap".to_owned(), |d| d.message.clone());
            return Err(bad(format!("stride {k}: {why}")));
        }
        chosen.push(SelectedStride { number: k, window, stride, record_stride });
    }
    Ok((SelectedStrides { windows: parts, strides: chosen, events, record_frames }, left_out))
}
