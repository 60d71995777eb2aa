//! Force plates of a C3D file: their `FORCE_PLATFORM` parameters and the
//! conversion of TYPE-2 / TYPE-4 analog channels into the lab-frame force,
//! centre of pressure and free moment of each plate.

use super::params::ParamSection;
use super::vec3::{add, cross, dot, mat_t_vec, mat_vec, norm, scale, sub, unit};
use super::{C3dPlate, COP_MIN_VERTICAL_N, PlateType};
use crate::error::{GaitDataError, Result};

/// A plate's parameters before its analog channels are converted.
pub(super) struct PlateSpec {
    number: usize,
    plate_type: PlateType,
    corners_m: [[f64; 3]; 4],
    origin_m: [f64; 3],
    /// 1-based analog channels Fx, Fy, Fz, Mx, My, Mz (TYPE-2) or the six raw channels (TYPE-4).
    channels: [usize; 6],
    /// Row-major calibration matrix (TYPE-4).
    cal: Option<[[f64; 6]; 6]>,
}

pub(super) fn plate_specs(prm: &ParamSection, unit_m: f64) -> Result<Vec<PlateSpec>> {
    let Some(group) = prm.groups.get("FORCE_PLATFORM") else { return Ok(Vec::new()) };
    let used = match group.get("USED") {
        Some(_) => prm.numbers("FORCE_PLATFORM", "USED")?.first().copied().unwrap_or(0.0) as usize,
        None => 0,
    };
    if used == 0 {
        return Ok(Vec::new());
    }
    let types = prm.numbers("FORCE_PLATFORM", "TYPE")?;
    if types.len() < used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "TYPE",
            format!("{} types for {used} plates", types.len()),
        ));
    }
    let corners = prm.numbers("FORCE_PLATFORM", "CORNERS")?;
    if corners.len() < 12 * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "CORNERS",
            format!("{} values for {used} plates (12 each)", corners.len()),
        ));
    }
    let origin = prm.numbers("FORCE_PLATFORM", "ORIGIN")?;
    if origin.len() < 3 * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "ORIGIN",
            format!("{} values for {used} plates (3 each)", origin.len()),
        ));
    }
    let chan_prm = prm.require("FORCE_PLATFORM", "CHANNEL")?;
    let per_plate = chan_prm.dims.first().copied().unwrap_or(6);
    let channels = prm.numbers("FORCE_PLATFORM", "CHANNEL")?;
    if per_plate < 6 || channels.len() < per_plate * used {
        return Err(prm.bad(
            "FORCE_PLATFORM",
            "CHANNEL",
            format!("{} channels of {per_plate} per plate for {used} plates", channels.len()),
        ));
    }
    let mut specs = Vec::with_capacity(used);
    let mut n_type4 = 0usize;
    for p in 0..used {
        let plate_type = match types[p] as i64 {
            2 => PlateType::Type2,
            4 => PlateType::Type4,
            other => {
                return Err(GaitDataError::C3dUnsupportedPlateType {
                    path: prm.path.clone(),
                    plate: p + 1,
                    plate_type: other,
                });
            }
        };
        let mut c = [[0.0; 3]; 4];
        for (k, ck) in c.iter_mut().enumerate() {
            for (a, v) in ck.iter_mut().enumerate() {
                *v = corners[12 * p + 3 * k + a] * unit_m;
            }
        }
        let o = [0, 1, 2].map(|a| origin[3 * p + a] * unit_m);
        let mut ch = [0usize; 6];
        for (k, v) in ch.iter_mut().enumerate() {
            let x = channels[per_plate * p + k];
            if x < 1.0 {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CHANNEL",
                    format!("plate {}: channel {} is {x}", p + 1, k + 1),
                ));
            }
            *v = x as usize;
        }
        let cal = if plate_type == PlateType::Type4 {
            let m = prm.numbers("FORCE_PLATFORM", "CAL_MATRIX")?;
            // Stored as (6, 6, n) with the first index fastest: element (row i,
            // column j) of plate k at i + 6 j + 36 k, i.e. column by column
            // (pinned by the TYPE-2 vs TYPE-4 test).
            let k = n_type4;
            n_type4 += 1;
            if m.len() < 36 * (k + 1) {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CAL_MATRIX",
                    format!("{} values for {} TYPE-4 plates (36 each)", m.len(), k + 1),
                ));
            }
            let mut cal = [[0.0; 6]; 6];
            for (i, row) in cal.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m[36 * k + i + 6 * j];
                }
            }
            Some(cal)
        } else {
            None
        };
        specs.push(PlateSpec {
            number: p + 1,
            plate_type,
            corners_m: c,
            origin_m: o,
            channels: ch,
            cal,
        });
    }
    Ok(specs)
}

/// Newton metres per unit of an analog moment channel.
pub(super) fn moment_unit_nm(prm: &ParamSection, unit: &str, channel: usize) -> Result<f64> {
    match unit.trim().to_ascii_lowercase().replace(['.', ' ', '*'], "").as_str() {
        "nmm" => Ok(1e-3),
        "nm" => Ok(1.0),
        other => Err(prm.bad(
            "ANALOG",
            "UNITS",
            format!("channel {channel}: `{other}`, expected Nmm or Nm for a plate moment"),
        )),
    }
}

impl PlateSpec {
    pub(super) fn convert(
        &self,
        prm: &ParamSection,
        analog: &c3dio::Analog,
        up: [f64; 3],
    ) -> Result<C3dPlate> {
        let n_ch = analog.cols();
        let units = &analog.units;
        for &ch in &self.channels {
            if ch > n_ch {
                return Err(prm.bad(
                    "FORCE_PLATFORM",
                    "CHANNEL",
                    format!(
                        "plate {}: channel {ch}, but the file has {n_ch} analog channels",
                        self.number
                    ),
                ));
            }
        }
        let unit_of = |ch: usize| units.get(ch - 1).map(String::as_str).unwrap_or("");
        for k in 0..3 {
            let u = unit_of(self.channels[k]).trim().to_ascii_uppercase();
            if self.plate_type == PlateType::Type2 && u != "N" {
                return Err(prm.bad(
                    "ANALOG",
                    "UNITS",
                    format!(
                        "plate {} force channel {}: `{u}`, expected N",
                        self.number, self.channels[k]
                    ),
                ));
            }
        }
        let m_unit = moment_unit_nm(prm, unit_of(self.channels[3]), self.channels[3])?;
        // Plate axes (C3D user guide): x from corner 2 to corner 1, y from corner 4 to corner 1.
        let c = &self.corners_m;
        let bad_corners = || {
            prm.bad(
                "FORCE_PLATFORM",
                "CORNERS",
                format!("plate {}: corners do not span a plane", self.number),
            )
        };
        let x = unit(sub(c[0], c[1])).ok_or_else(bad_corners)?;
        let y0 = sub(c[0], c[3]);
        let z = unit(cross(x, y0)).ok_or_else(bad_corners)?;
        let y = cross(z, x);
        let axes = [x, y, z];
        let centre = scale(add(add(c[0], c[1]), add(c[2], c[3])), 0.25);
        // The transducer origin lies below the working surface. ORIGIN is the
        // surface centre seen from the transducer origin (plate axes); files
        // that give it with the opposite sign (the Vicon 370 samples) are
        // reversed and flagged.
        let mut o = self.origin_m;
        let origin_sign_reversed = dot(mat_vec(&axes, o), up) < 0.0;
        if origin_sign_reversed {
            o = scale(o, -1.0);
        }
        let transducer = sub(centre, mat_vec(&axes, o));
        let labelled = self.wrench(analog, &axes, centre, transducer, m_unit, up);
        // The centre of pressure must lie on the plate. Some files (the Vicon 370
        // samples) label their moment channels `Nm` but store N mm; when the
        // COP is off the plate with the label's unit and on it with 1/1000 of
        // it, the latter is used and flagged.
        let (w, moment_unit_corrected) = if self.cop_on_plate(&labelled.2) {
            (labelled, false)
        } else {
            let milli = self.wrench(analog, &axes, centre, transducer, m_unit * 1e-3, up);
            if (m_unit - 1.0).abs() < 1e-12 && self.cop_on_plate(&milli.2) {
                (milli, true)
            } else {
                return Err(prm.bad(
                    "ANALOG",
                    "UNITS",
                    format!(
                        "plate {}: with moment unit `{}` the centre of pressure falls off the plate",
                        self.number,
                        unit_of(self.channels[3])
                    ),
                ));
            }
        };
        let (f_lab, m_lab, cop, free, load_sign_reversed) = w;
        Ok(C3dPlate {
            number: self.number,
            plate_type: self.plate_type,
            corners_m: self.corners_m,
            centre_m: centre,
            axes,
            origin_m: o,
            origin_sign_reversed,
            load_sign_reversed,
            moment_unit_corrected,
            force_n: f_lab,
            moment_origin_nm: m_lab,
            cop_m: cop,
            free_moment_nm: free,
        })
    }
    /// Force, moment about the lab origin, COP and free moment per analog sample, and the load-sign flag.
    #[allow(clippy::type_complexity, reason = "one private tuple of the five per-sample series")]
    fn wrench(
        &self,
        analog: &c3dio::Analog,
        axes: &[[f64; 3]; 3],
        centre: [f64; 3],
        transducer: [f64; 3],
        m_unit: f64,
        up: [f64; 3],
    ) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<f64>, bool) {
        let axes = *axes;
        let z = axes[2];
        let rows = analog.rows();
        let mut f_lab = Vec::with_capacity(rows);
        let mut m_lab = Vec::with_capacity(rows);
        for r in 0..rows {
            let s: [f64; 6] = std::array::from_fn(|k| analog[r][self.channels[k] - 1]);
            let w: [f64; 6] = match &self.cal {
                None => s,
                Some(cal) => std::array::from_fn(|i| (0..6).map(|j| cal[i][j] * s[j]).sum()),
            };
            let f = mat_vec(&axes, [w[0], w[1], w[2]]);
            let m_o = mat_vec(&axes, [w[3] * m_unit, w[4] * m_unit, w[5] * m_unit]);
            f_lab.push(f);
            m_lab.push(add(m_o, cross(transducer, f)));
        }
        // The subject can only push down on a plate: the ground reaction on the
        // subject points up. Files whose channels give the load on the plate are negated.
        let vertical_sum: f64 = f_lab.iter().map(|f| dot(*f, up)).sum();
        let load_sign_reversed = vertical_sum < 0.0;
        if load_sign_reversed {
            for (f, m) in f_lab.iter_mut().zip(m_lab.iter_mut()) {
                *f = scale(*f, -1.0);
                *m = scale(*m, -1.0);
            }
        }
        let z_up = dot(z, up).signum();
        let mut cop = Vec::with_capacity(rows);
        let mut free = Vec::with_capacity(rows);
        for (f, m0) in f_lab.iter().zip(&m_lab) {
            if dot(*f, up) < COP_MIN_VERTICAL_N {
                cop.push([f64::NAN; 3]);
                free.push(f64::NAN);
                continue;
            }
            // Moment about the surface centre in plate axes; the COP q (in the
            // surface plane) is where the moment has no in-plane part:
            // M_S = q × F + T z.
            let ms = mat_t_vec(&axes, sub(*m0, cross(centre, *f)));
            let fp = mat_t_vec(&axes, *f);
            let qx = -ms[1] / fp[2];
            let qy = ms[0] / fp[2];
            let t = ms[2] - (qx * fp[1] - qy * fp[0]);
            cop.push(add(centre, mat_vec(&axes, [qx, qy, 0.0])));
            free.push(t * z_up);
        }
        (f_lab, m_lab, cop, free, load_sign_reversed)
    }

    /// Median horizontal distance of the loaded COP from the plate centre within the half-diagonal + 5 cm.
    fn cop_on_plate(&self, cop: &[[f64; 3]]) -> bool {
        let c = &self.corners_m;
        let centre = [0, 1, 2].map(|k| 0.25 * (c[0][k] + c[1][k] + c[2][k] + c[3][k]));
        let half_diag = 0.5 * norm(sub(c[0], c[2]));
        let mut d: Vec<f64> =
            cop.iter().filter(|p| p[0].is_finite()).map(|p| norm(sub(*p, centre))).collect();
        if d.is_empty() {
            return true;
        }
        d.sort_by(f64::total_cmp);
        d[d.len() / 2] <= half_diag + 0.05
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    /// A wrench built forward (force F at COP p with free moment T about the
    /// vertical, seen from a plate whose axes are x = -X, y = +Y, z = -Z, like
    /// the Vicon samples' plates, transducer 40 mm below the surface) and
    /// turned into TYPE-2 channels by hand; the reader must give back F, p, T
    /// and the moment about the lab origin p × F + T up.
    #[test]
    fn type2_channels_give_back_the_wrench_that_made_them() {
        let up = [0.0, 0.0, 1.0];
        // Corners: c1 - c2 along -X, c1 - c4 along +Y; surface centre (0.7, 0.6, 0).
        let corners = [[0.5, 0.8, 0.0], [0.9, 0.8, 0.0], [0.9, 0.4, 0.0], [0.5, 0.4, 0.0]];
        let centre = [0.7, 0.6, 0.0];
        let axes = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        // Surface centre seen from the transducer, plate axes: 40 mm "up" = -z_p, plus a small offset.
        let origin = [0.001, -0.002, -0.04];
        let transducer = sub(centre, mat_vec(&axes, origin));
        let f = [35.0, -12.0, 680.0];
        let p = [0.76, 0.55, 0.0];
        let t = 1.5;
        let m_o_lab = add(cross(sub(p, transducer), f), scale(up, t));
        let fp = mat_t_vec(&axes, f);
        let mp = mat_t_vec(&axes, m_o_lab);
        let mut analog = c3dio::Analog::default();
        // Moments in N mm, as the channel units say.
        analog.push_row(vec![fp[0], fp[1], fp[2], mp[0] * 1e3, mp[1] * 1e3, mp[2] * 1e3]);
        analog.units = ["N", "N", "N", "Nmm", "Nmm", "Nmm"].map(String::from).to_vec();
        let spec = PlateSpec {
            number: 1,
            plate_type: PlateType::Type2,
            corners_m: corners,
            origin_m: origin,
            channels: [1, 2, 3, 4, 5, 6],
            cal: None,
        };
        let prm = ParamSection {
            path: "mem.c3d".into(),
            groups: BTreeMap::new(),
            header_points: 0,
            header_analog_per_frame: 6,
            first_frame: 1,
            last_frame: 1,
            header_scale: -1.0,
            data_start_block: 3,
        };
        let plate = spec.convert(&prm, &analog, up).unwrap();
        assert!(
            !plate.origin_sign_reversed
                && !plate.load_sign_reversed
                && !plate.moment_unit_corrected
        );
        let close = |a: [f64; 3], b: [f64; 3], tol: f64| (0..3).all(|k| (a[k] - b[k]).abs() < tol);
        assert!(close(plate.force_n[0], f, 1e-9));
        assert!(close(plate.cop_m[0], p, 1e-12), "{:?}", plate.cop_m[0]);
        assert!((plate.free_moment_nm[0] - t).abs() < 1e-9);
        let m0 = add(cross(p, f), scale(up, t));
        assert!(close(plate.moment_origin_nm[0], m0, 1e-9));
        // The same wrench with the origin vector's sign reversed (transducer "above"):
        // flagged and read the same.
        let spec = PlateSpec { origin_m: scale(origin, -1.0), ..spec };
        let plate = spec.convert(&prm, &analog, up).unwrap();
        assert!(plate.origin_sign_reversed);
        assert!(close(plate.cop_m[0], p, 1e-12));
    }
}
