//! A bounds-checked reader of the C3D header words and parameter section.
//!
//! `c3dio` decodes the data section (points and analog samples, integer or
//! float, Intel/DEC/MIPS) and is used for that. Its parameter handling
//! consumes the parameters it interprets, and in version 0.8.0 it drops
//! `FORCE_PLATFORM:CAL_MATRIX` (the per-plate matrices end up past the end of
//! the per-plate list) and reads `EVENT:TIMES` as empty, so the force plate and
//! event parameters are read here, from the same bytes. Every index is
//! checked: a damaged file gives [`GaitDataError::C3dTruncated`] or
//! [`GaitDataError::C3dBadParameter`], never a panic.
//!
//! Layout (C3D user guide, "The parameter section"): the section starts at
//! the 512-byte block named by header byte 0; its 4th byte is the processor
//! type (84 Intel, 85 DEC, 86 SGI/MIPS). Then records follow, each with a
//! signed name length, a group id (negative for a group, the owning group's
//! id for a parameter), the name, a 16-bit offset to the next record; a
//! parameter then has its type (-1 char, 1 byte, 2 int16, 4 float), its
//! dimensions and its data, first index fastest.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{GaitDataError, Result};

/// Byte order and float format of a C3D file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Processor {
    /// Little-endian integers, IEEE floats.
    Intel,
    /// Little-endian integers, VAX F-floating floats.
    Dec,
    /// Big-endian integers, IEEE floats.
    Mips,
}

impl Processor {
    pub(crate) fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Processor::Intel | Processor::Dec => u16::from_le_bytes(b),
            Processor::Mips => u16::from_be_bytes(b),
        }
    }

    pub(crate) fn i16(self, b: [u8; 2]) -> i16 {
        self.u16(b) as i16
    }

    pub(crate) fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            // VAX F-floating: two little-endian 16-bit words, high word first,
            // exponent biased by 128 with a 0.1f mantissa, i.e. 4 times the
            // IEEE value of the same bits; subtracting 1 from the byte that
            // holds the top exponent bits divides by 4.
            Processor::Dec => {
                if b[1] & 0x7f == 0 {
                    0.0
                } else {
                    f32::from_le_bytes([b[2], b[3], b[0], b[1] - 1])
                }
            }
        }
    }
}

/// Data of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ParamData {
    /// Characters (type -1), as bytes.
    Chars(Vec<u8>),
    /// Bytes (type 1).
    Bytes(Vec<u8>),
    /// 16-bit integers (type 2).
    Ints(Vec<i16>),
    /// Floats (type 4).
    Floats(Vec<f32>),
}

/// One parameter: its dimensions (first fastest) and data.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Param {
    pub(crate) dims: Vec<usize>,
    pub(crate) data: ParamData,
}

/// Header words and the parameters of a C3D file, by `GROUP` then `NAME` (upper case).
#[derive(Debug, Clone)]
pub(crate) struct ParamSection {
    pub(crate) path: PathBuf,
    pub(crate) groups: BTreeMap<String, BTreeMap<String, Param>>,
    /// Header: number of points per frame.
    pub(crate) header_points: usize,
    /// Header: analog samples per frame (all channels).
    pub(crate) header_analog_per_frame: usize,
    /// Header: first and last frame.
    pub(crate) first_frame: usize,
    pub(crate) last_frame: usize,
    /// Header: point scale; negative means float data.
    pub(crate) header_scale: f32,
    /// Header: first block of the data section (1-based).
    pub(crate) data_start_block: usize,
}

impl ParamSection {
    /// Parse the header and the parameter section of `bytes` (the whole file).
    pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<Self> {
        let truncated = |section: &'static str, needed: usize| GaitDataError::C3dTruncated {
            path: path.to_owned(),
            section,
            needed_bytes: needed,
            found_bytes: bytes.len(),
        };
        if bytes.len() < 512 {
            return Err(truncated("header", 512));
        }
        let param_block = bytes[0] as usize;
        if param_block == 0 || bytes[1] != 0x50 {
            return Err(GaitDataError::C3dBadParameter {
                path: path.to_owned(),
                group: "HEADER".into(),
                parameter: "word 1".into(),
                reason: format!(
                    "bytes {:#04x} {:#04x}: not a C3D file (byte 2 must be 0x50)",
                    bytes[0], bytes[1]
                ),
            });
        }
        let start = (param_block - 1) * 512;
        if bytes.len() < start + 512 {
            return Err(truncated("parameter section", start + 512));
        }
        let processor = match bytes[start + 3] {
            84 => Processor::Intel,
            85 => Processor::Dec,
            86 => Processor::Mips,
            other => {
                return Err(GaitDataError::C3dBadParameter {
                    path: path.to_owned(),
                    group: "PARAMETER SECTION".into(),
                    parameter: "processor type".into(),
                    reason: format!("{other}: expected 84 (Intel), 85 (DEC) or 86 (MIPS)"),
                });
            }
        };
        let p = processor;
        let w = |i: usize| p.u16([bytes[2 * i], bytes[2 * i + 1]]) as usize;
        let header_scale = p.f32([bytes[12], bytes[13], bytes[14], bytes[15]]);
        let data_start_block = w(8);
        let n_blocks = bytes[start + 2] as usize;
        let end = (start + 512 * n_blocks.max(1)).min(bytes.len());
        if data_start_block == 0 || (data_start_block - 1) * 512 > bytes.len() {
            return Err(truncated("data section", data_start_block.saturating_sub(1) * 512));
        }
        let section = &bytes[start..end];
        let groups = parse_records(path, section, p)?;
        Ok(Self {
            path: path.to_owned(),
            groups,
            header_points: w(1),
            header_analog_per_frame: w(2),
            first_frame: w(3),
            last_frame: w(4),
            header_scale,
            data_start_block,
        })
    }

    /// The group called `group`.
    pub(crate) fn group(&self, group: &str) -> Result<&BTreeMap<String, Param>> {
        self.groups.get(group).ok_or_else(|| GaitDataError::C3dMissingGroup {
            path: self.path.clone(),
            group: group.to_owned(),
        })
    }

    /// `GROUP:NAME`, if present.
    pub(crate) fn get(&self, group: &str, name: &str) -> Option<&Param> {
        self.groups.get(group).and_then(|g| g.get(name))
    }

    /// `GROUP:NAME`, or a typed error naming it.
    pub(crate) fn require(&self, group: &str, name: &str) -> Result<&Param> {
        self.group(group)?.get(name).ok_or_else(|| GaitDataError::C3dMissingParameter {
            path: self.path.clone(),
            group: group.to_owned(),
            parameter: name.to_owned(),
        })
    }

    pub(crate) fn bad(&self, group: &str, name: &str, reason: String) -> GaitDataError {
        GaitDataError::C3dBadParameter {
            path: self.path.clone(),
            group: group.to_owned(),
            parameter: name.to_owned(),
            reason,
        }
    }

    /// Numbers of `GROUP:NAME` (ints, bytes or floats) as f64.
    pub(crate) fn numbers(&self, group: &str, name: &str) -> Result<Vec<f64>> {
        let prm = self.require(group, name)?;
        match &prm.data {
            ParamData::Ints(v) => Ok(v.iter().map(|&x| f64::from(x)).collect()),
            ParamData::Bytes(v) => Ok(v.iter().map(|&x| f64::from(x)).collect()),
            ParamData::Floats(v) => Ok(v.iter().map(|&x| f64::from(x)).collect()),
            ParamData::Chars(_) => {
                Err(self.bad(group, name, "text where numbers are required".into()))
            }
        }
    }

    /// Strings of `GROUP:NAME` (a character parameter, first dimension = length), trimmed.
    pub(crate) fn strings(&self, group: &str, name: &str) -> Result<Vec<String>> {
        let prm = self.require(group, name)?;
        let ParamData::Chars(c) = &prm.data else {
            return Err(self.bad(group, name, "numbers where text is required".into()));
        };
        let len = prm.dims.first().copied().unwrap_or(c.len()).max(1);
        Ok(c.chunks(len)
            .map(|s| {
                s.iter()
                    .map(|&b| if b == 0 { ' ' } else { b as char })
                    .collect::<String>()
                    .trim()
                    .to_owned()
            })
            .collect())
    }
}

fn parse_records(
    path: &Path,
    s: &[u8],
    p: Processor,
) -> Result<BTreeMap<String, BTreeMap<String, Param>>> {
    let bad = |reason: String| GaitDataError::C3dBadParameter {
        path: path.to_owned(),
        group: "PARAMETER SECTION".into(),
        parameter: "record".into(),
        reason,
    };
    let get = |i: usize| s.get(i).copied().ok_or_else(|| bad(format!("record runs past byte {i}")));
    let mut group_names: BTreeMap<i8, String> = BTreeMap::new();
    let mut params: Vec<(i8, String, Param)> = Vec::new();
    let mut i = 4usize;
    // Each record moves the cursor forward; the count bounds a corrupt loop.
    for _ in 0..s.len() {
        if i + 1 >= s.len() {
            break;
        }
        let name_len = (get(i)? as i8).unsigned_abs() as usize;
        let id = get(i + 1)? as i8;
        if name_len == 0 || id == 0 {
            break;
        }
        let name_start = i + 2;
        let name_bytes = s
            .get(name_start..name_start + name_len)
            .ok_or_else(|| bad(format!("name at byte {name_start} runs past the section")))?;
        let name = String::from_utf8_lossy(name_bytes).trim().to_ascii_uppercase();
        let off_at = name_start + name_len;
        let offset = p.u16([get(off_at)?, get(off_at + 1)?]) as usize;
        let next = if offset == 0 { 0 } else { off_at + offset };
        if id < 0 {
            group_names.insert(-id, name);
        } else {
            let mut j = off_at + 2;
            let ty = get(j)? as i8;
            let n_dims = get(j + 1)? as usize;
            j += 2;
            let mut dims = Vec::with_capacity(n_dims);
            for k in 0..n_dims {
                dims.push(get(j + k)? as usize);
            }
            j += n_dims;
            let count: usize = dims.iter().product();
            let elem = match ty {
                -1 | 1 => 1,
                2 => 2,
                4 => 4,
                other => return Err(bad(format!("parameter `{name}` has data type {other}"))),
            };
            let raw = s
                .get(j..j + count * elem)
                .ok_or_else(|| bad(format!("data of parameter `{name}` runs past the section")))?;
            let data = match ty {
                -1 => ParamData::Chars(raw.to_vec()),
                1 => ParamData::Bytes(raw.to_vec()),
                2 => ParamData::Ints(raw.chunks(2).map(|c| p.i16([c[0], c[1]])).collect()),
                _ => ParamData::Floats(
                    raw.chunks(4).map(|c| p.f32([c[0], c[1], c[2], c[3]])).collect(),
                ),
            };
            params.push((id, name, Param { dims, data }));
        }
        if next <= i {
            break;
        }
        i = next;
    }
    let mut groups: BTreeMap<String, BTreeMap<String, Param>> =
        group_names.values().map(|g| (g.clone(), BTreeMap::new())).collect();
    for (id, name, prm) in params {
        if let Some(g) = group_names.get(&id) {
            groups.entry(g.clone()).or_default().insert(name, prm);
        }
    }
    Ok(groups)
}
