//! The sagittal plane of a C3D trial (walking direction and up, found from
//! the markers) and the projection of the trial onto it as a [`Trial2d`].

use super::vec3::{add, cross, dot, norm, scale, sub};
use super::{C3dTrial, Marker3d};
use crate::error::{GaitDataError, Result};
use crate::table::{ForcePlate2d, Marker2d, Trial2d};

/// The sagittal plane of a trial: forward (walking direction) and up, unit lab vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sagittal {
    /// Walking direction, horizontal, lab frame.
    pub forward: [f64; 3],
    /// Upward vertical, lab frame.
    pub up: [f64; 3],
}

impl Sagittal {
    /// Axis to the walker's right: `forward × up` (the 2-D `z`, out of the x-y plane).
    pub fn right(&self) -> [f64; 3] {
        cross(self.forward, self.up)
    }
}

impl C3dTrial {
    /// The sagittal plane: [`C3dTrial::up`] and the walking direction.
    ///
    /// The walking direction is the lab horizontal axis (±X or ±Y, whichever is
    /// horizontal) along which the pelvis/hip markers (`SACR`, `*ASI`, `*PSI`,
    /// `*GTRO`, `*GT`) travel farthest when they travel at least 0.5 m
    /// (overground); otherwise (a treadmill) the axis of the mean horizontal
    /// heel- or ankle-to-toe vector of the feet, whose sign says which way the
    /// feet point.
    ///
    /// # Errors
    /// [`GaitDataError::MarkerRoleMissing`] when neither pelvis/hip nor foot markers are present.
    pub fn sagittal(&self) -> Result<Sagittal> {
        let up = self.up;
        let horizontal: Vec<[f64; 3]> = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .into_iter()
            .filter(|a| dot(*a, up).abs() < 0.5)
            .collect();
        let pelvis: Vec<&Marker3d> = self
            .markers
            .iter()
            .filter(|(k, _)| {
                let b = k.rsplit_once(':').map_or(k.as_str(), |(_, b)| b).to_ascii_uppercase();
                let b = b.trim_start_matches(['R', 'L', '.']);
                matches!(b, "SACR" | "ASI" | "ASIS" | "PSI" | "PSIS" | "GTRO" | "GT")
            })
            .map(|(_, m)| m)
            .collect();
        let travel = |m: &Marker3d| -> Option<[f64; 3]> {
            let first = m.xyz_m.iter().find(|p| p[0].is_finite())?;
            let last = m.xyz_m.iter().rev().find(|p| p[0].is_finite())?;
            Some(sub(*last, *first))
        };
        let mut d = [0.0; 3];
        let mut n = 0.0;
        for m in &pelvis {
            if let Some(t) = travel(m) {
                d = add(d, t);
                n += 1.0;
            }
        }
        let pelvis_dir = (n > 0.0).then(|| scale(d, 1.0 / n));
        let best_axis = |v: [f64; 3]| -> Option<[f64; 3]> {
            let a =
                horizontal.iter().max_by(|a, b| dot(**a, v).abs().total_cmp(&dot(**b, v).abs()))?;
            let s = dot(*a, v);
            (s != 0.0 && s.is_finite()).then(|| scale(*a, s.signum()))
        };
        if let Some(v) = pelvis_dir {
            let h = sub(v, scale(up, dot(v, up)));
            if norm(h) >= 0.5
                && let Some(f) = best_axis(h)
            {
                return Ok(Sagittal { forward: f, up });
            }
        }
        let mut foot = [0.0; 3];
        for side in ["R", "L"] {
            let back = ["HEE", "HEEL", "ANK", "LM"]
                .iter()
                .find_map(|b| self.marker(&format!("{side}{b}")));
            let front = ["TOE", "MT5", "MT2", "TOE1"]
                .iter()
                .find_map(|b| self.marker(&format!("{side}{b}")));
            if let (Some((_, b)), Some((_, f))) = (back, front) {
                for (p, q) in b.xyz_m.iter().zip(&f.xyz_m) {
                    let v = sub(*q, *p);
                    if v.iter().all(|x| x.is_finite()) {
                        foot = add(foot, sub(v, scale(up, dot(v, up))));
                    }
                }
            }
        }
        best_axis(foot).map(|f| Sagittal { forward: f, up }).ok_or_else(|| {
            GaitDataError::MarkerRoleMissing {
                path: self.source.clone(),
                role: "walking direction",
                side: "either",
                looked_for: vec![
                    "SACR, *ASI, *PSI, *GTRO (pelvis travel)".into(),
                    "*HEE/*ANK/*LM with *TOE/*MT5 (foot direction)".into(),
                ],
                hint: "the walking direction cannot be found from these markers".into(),
            }
        })
    }

    /// Project onto `plane`: every marker as `x = p·forward`, `y = p·up` (m); the
    /// force plate of the [`Trial2d`] is the sum of all plates, averaged over
    /// the analog samples of each frame: `Fx = F·forward`, `Fy = F·up`,
    /// `Mz = M_origin·(forward × up)`, the moment about the lab origin about the
    /// axis to the walker's right (counter-clockwise seen from the right, as
    /// [`ForcePlate2d`]). `None` without plates.
    ///
    /// # Errors
    /// [`GaitDataError::InvalidParameter`] for a non-positive mass.
    pub fn to_trial2d(&self, body_mass_kg: f64, plane: &Sagittal) -> Result<Trial2d> {
        if !(body_mass_kg.is_finite() && body_mass_kg > 0.0) {
            return Err(GaitDataError::InvalidParameter {
                parameter: "body_mass_kg",
                value: body_mass_kg,
                reason: "must be finite and positive".into(),
            });
        }
        let markers = self
            .markers
            .iter()
            .map(|(k, m)| {
                let x_m = m.xyz_m.iter().map(|p| dot(*p, plane.forward)).collect();
                let y_m = m.xyz_m.iter().map(|p| dot(*p, plane.up)).collect();
                (k.clone(), Marker2d { x_m, y_m })
            })
            .collect();
        let force_plate = (!self.plates.is_empty()).then(|| {
            let (fx, fy, mz) = self.frame_mean_2d(plane, |_| true);
            ForcePlate2d { fx_n: fx, fy_n: fy, mz_nm: mz }
        });
        Ok(Trial2d {
            source: self.source.clone(),
            time_s: self.time_s.clone(),
            row_lines: Vec::new(),
            markers,
            force_plate,
            body_mass_kg,
        })
    }

    /// Sagittal Fx, Fy, Mz of the plates selected by `use_plate(plate index)`,
    /// averaged over the analog samples of each marker frame.
    pub(crate) fn frame_mean_2d(
        &self,
        plane: &Sagittal,
        use_plate: impl Fn(usize) -> bool,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let r = plane.right();
        let n = self.len();
        let spc = self.analog_per_frame.max(1);
        let mut fx = vec![0.0; n];
        let mut fy = vec![0.0; n];
        let mut mz = vec![0.0; n];
        for (p, plate) in self.plates.iter().enumerate() {
            if !use_plate(p) {
                continue;
            }
            for i in 0..n {
                let samples = (i * spc..(i + 1) * spc).filter(|&k| k < plate.force_n.len());
                let (mut a, mut b, mut c, mut cnt) = (0.0, 0.0, 0.0, 0.0);
                for k in samples {
                    a += dot(plate.force_n[k], plane.forward);
                    b += dot(plate.force_n[k], plane.up);
                    c += dot(plate.moment_origin_nm[k], r);
                    cnt += 1.0;
                }
                if cnt > 0.0 {
                    fx[i] += a / cnt;
                    fy[i] += b / cnt;
                    mz[i] += c / cnt;
                }
            }
        }
        (fx, fy, mz)
    }
}
