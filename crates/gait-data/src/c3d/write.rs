//! Export of a sagittal [`Trial2d`] as a C3D file, with `c3dio`'s writer.

use std::path::Path;

use c3dio::{AnalogOffset, C3d, DataFormat, ForcePlatform, ForcePlatformType, MarkerPoint};

use crate::error::{GaitDataError, Result};
use crate::table::Trial2d;

/// Write `trial` as a C3D file (Intel, float data).
///
/// Layout: lab X = the trial's `x` (forward), Z = its `y` (up), Y = 0 (the
/// trial is planar; Y points to the walker's left); markers in mm
/// (`POINT:UNITS = mm`) at the trial's frame rate (from the median step),
/// the first frame numbered so that the C3D clock (frame 1 at 0 s) gives the
/// trial's start time. A force plate, if any, becomes one TYPE-2 plate whose axes
/// are the lab axes and whose transducer origin and surface centre are the
/// lab origin (corners at x = ±1 m, y = ±0.5 m), with one analog sample per
/// frame: `FX = Fx`, `FY = 0`, `FZ = Fy` (N), `MX = 0`, `MY = -Mz`, `MZ = 0`
/// (N m; the 2-D moment about the lab origin, counter-clockwise seen from the
/// right, is minus the moment about +Y). Values are stored as 32-bit floats,
/// so they read back rounded to single precision.
///
/// # Errors
/// [`GaitDataError::TooFewSamples`] with fewer than two frames,
/// [`GaitDataError::InvalidParameter`] when the frame numbers pass 65535,
/// [`GaitDataError::C3dWrite`] when the file cannot be written.
pub fn write_trial2d_c3d(trial: &Trial2d, path: &Path) -> Result<()> {
    let dt = trial.median_step_s()?;
    let rate = (1.0 / dt) as f32;
    // Frame 1 is at 0 s on the C3D clock; the first frame number keeps the trial's start time.
    let first = (trial.time_s[0] * f64::from(rate)).round() + 1.0;
    let last = first + trial.len() as f64 - 1.0;
    if !(first >= 1.0 && last <= f64::from(u16::MAX)) {
        return Err(GaitDataError::InvalidParameter {
            parameter: "trial.time_s",
            value: trial.time_s[0],
            reason: format!(
                "frames {first}..{last} do not fit the C3D header's 16-bit frame numbers"
            ),
        });
    }
    let mut c3d = C3d::new();
    for g in ["POINT", "ANALOG", "FORCE_PLATFORM", "EVENT"] {
        c3d.parameters.insert_group(g, String::new());
    }
    let names: Vec<&String> = trial.markers.keys().collect();
    c3d.points.labels = names.iter().map(|s| (*s).clone()).collect();
    c3d.points.descriptions = names.iter().map(|_| String::new()).collect();
    c3d.points.units = ['m', 'm', ' ', ' '];
    c3d.points.frame_rate = rate;
    c3d.points.scale_factor = 1.0;
    c3d.points.format = DataFormat::Float;
    c3d.points.first_frame = first as u16;
    c3d.points.last_frame = last as u16;
    for i in 0..trial.len() {
        let row: Vec<MarkerPoint> = names
            .iter()
            .map(|n| {
                let m = &trial.markers[*n];
                let (x, y) = (m.x_m[i], m.y_m[i]);
                if x.is_finite() && y.is_finite() {
                    MarkerPoint::new((x * 1000.0) as f32, 0.0, (y * 1000.0) as f32)
                } else {
                    let mut p = MarkerPoint::new(0.0, 0.0, 0.0);
                    p.residual = -1.0;
                    p
                }
            })
            .collect();
        if !row.is_empty() {
            c3d.points.push_row(row);
        }
    }
    if let Some(fp) = &trial.force_plate {
        let a = &mut c3d.analog;
        a.labels = ["FX1", "FY1", "FZ1", "MX1", "MY1", "MZ1"].map(String::from).to_vec();
        a.descriptions = vec![String::new(); 6];
        a.units = ["N", "N", "N", "Nm", "Nm", "Nm"].map(String::from).to_vec();
        a.scales = vec![1.0; 6];
        a.offset = AnalogOffset::Signed(vec![0; 6]);
        a.gen_scale = 1.0;
        a.bits = 16;
        a.rate = rate;
        a.samples_per_channel_per_frame = 1;
        a.samples_per_frame = 6;
        for i in 0..trial.len() {
            a.push_row(vec![fp.fx_n[i], 0.0, fp.fy_n[i], 0.0, -fp.mz_nm[i], 0.0]);
        }
        let mut plate =
            ForcePlatform { plate_type: ForcePlatformType::Type2, ..Default::default() };
        let corners = [[1.0, 0.5, 0.0], [-1.0, 0.5, 0.0], [-1.0, -0.5, 0.0], [1.0, -0.5, 0.0]];
        for (k, c) in corners.iter().enumerate() {
            plate.corners[k] = c.map(|v: f64| (v * 1000.0) as f32);
        }
        plate.channels = [1, 2, 3, 4, 5, 6, 0, 0];
        c3d.forces.force_platforms.push(plate);
        c3d.forces.zero = [1, 0];
    }
    c3d.write_path(path.to_owned()).map_err(|source| GaitDataError::C3dWrite {
        path: path.to_owned(),
        source: Box::new(source),
    })?;
    Ok(())
}
