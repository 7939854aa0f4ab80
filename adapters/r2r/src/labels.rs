//! The label tables of the data directory (`labels/`): raw Matterport categories and raw ScanNet
//! labels mapped to NYU40 and mpcat40, and the class lists of the detectors (ScanNet20,
//! ScanNet200 in the official and in ESAM's order, mpcat40, NYU40).
//!
//! TSV errors name `file: line N`; JSON errors name `file:line:column`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use vlnbound_core::text::normalize_label;
use vlnbound_core::tsv::{TsvRow, TsvTable};

use crate::R2rError;
use vlnbound_io::read_json;

/// The mpcat40 categories that are structure, not landmarks: a navigator does not walk to a
/// wall or a ceiling, and `void` / `unlabeled` carry no meaning. `floor` is not among them
/// because mpcat40 files rugs, mats, carpets and landings under it; see
/// [`MatterportLabels::is_structural`] for the floor itself.
pub const STRUCTURAL_CATEGORIES: [&str; 4] = ["wall", "ceiling", "void", "unlabeled"];

/// The category of a raw name that no table maps.
pub const UNKNOWN_CATEGORY: &str = "unknown";

/// Whether an mpcat40 category is structure (see [`STRUCTURAL_CATEGORIES`]).
pub fn is_structural(mpcat40: &str) -> bool {
    STRUCTURAL_CATEGORIES.contains(&mpcat40)
}

/// The directory of the label tables under a data directory.
pub fn labels_dir(data_dir: &Path) -> PathBuf {
    data_dir.join("labels")
}

/// One row of `matterport_category_mappings.tsv`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MatterportLabel {
    /// The raw category as annotated (`"sofa chair"`).
    pub raw_category: String,
    /// The cleaned category (`"chair"`).
    pub category: String,
    /// NYU40 class id (1..=40), if mapped.
    pub nyu40_id: Option<u32>,
    /// NYU40 class name (`"chair"`, `"otherprop"`), if mapped.
    pub nyu40: Option<String>,
    /// mpcat40 index (0..=41), if mapped.
    pub mpcat40_index: Option<u32>,
    /// mpcat40 name (`"chair"`, `"objects"`), if mapped.
    pub mpcat40: Option<String>,
}

/// Raw Matterport category -> category, NYU40 and mpcat40.
#[derive(Debug, Clone, Default)]
pub struct MatterportLabels {
    by_raw: BTreeMap<String, MatterportLabel>,
    by_normalized: BTreeMap<String, String>,
}

impl MatterportLabels {
    /// Loads `labels/matterport_category_mappings.tsv` of a data directory.
    pub fn load(data_dir: &Path) -> Result<Self, R2rError> {
        let path = labels_dir(data_dir).join("matterport_category_mappings.tsv");
        let text = std::fs::read_to_string(&path).map_err(|e| R2rError::io(&path, e))?;
        Self::parse(&path, &text)
    }

    /// Parses the content of a `matterport_category_mappings.tsv` (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, R2rError> {
        let table = Tsv::parse(path, text)?;
        let cols = table.columns(&["raw_category", "category", "nyu40id", "nyu40class", "mpcat40index", "mpcat40"])?;
        let mut out = Self::default();
        for row in table.rows() {
            let label = MatterportLabel {
                raw_category: row.field(cols[0]).to_string(),
                category: row.field(cols[1]).to_string(),
                nyu40_id: table.number(row, cols[2])?,
                nyu40: Tsv::optional(row, cols[3]),
                mpcat40_index: table.number(row, cols[4])?,
                mpcat40: Tsv::optional(row, cols[5]),
            };
            if label.raw_category.is_empty() {
                return Err(table.error(row.line, "empty `raw_category`"));
            }
            if out.by_raw.contains_key(&label.raw_category) {
                return Err(table.error(row.line, format!("raw category `{}` appears twice", label.raw_category)));
            }
            out.by_normalized.entry(normalize_label(&label.raw_category)).or_insert_with(|| label.raw_category.clone());
            out.by_raw.insert(label.raw_category.clone(), label);
        }
        Ok(out)
    }

    /// The row of a raw name: exact match first, then after [`normalize_label`] (so REVERIE's
    /// `sofa#chair` and `Sofa Chair` find `sofa chair`).
    pub fn get(&self, raw: &str) -> Option<&MatterportLabel> {
        self.by_raw.get(raw).or_else(|| self.by_normalized.get(&normalize_label(raw)).and_then(|k| self.by_raw.get(k)))
    }

    /// The mpcat40 category of a raw name, [`UNKNOWN_CATEGORY`] if unmapped.
    pub fn mpcat40_of(&self, raw: &str) -> &str {
        self.get(raw).and_then(|l| l.mpcat40.as_deref()).unwrap_or(UNKNOWN_CATEGORY)
    }

    /// Whether a raw name is structure: its mpcat40 category is structural, or it is the floor
    /// itself (mpcat40 `floor` with the cleaned category `floor` or `floor /<where>`, not a rug
    /// or a mat). Unmapped names are not structural.
    pub fn is_structural(&self, raw: &str) -> bool {
        self.get(raw).is_some_and(|l| {
            let mpcat40 = l.mpcat40.as_deref().unwrap_or("");
            is_structural(mpcat40)
                || (mpcat40 == "floor" && (l.category == "floor" || l.category.starts_with("floor /")))
        })
    }

    /// All rows, by raw category.
    pub fn iter(&self) -> impl Iterator<Item = &MatterportLabel> {
        self.by_raw.values()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.by_raw.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.by_raw.is_empty()
    }
}

/// One row of `scannetv2-labels.combined.tsv`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanNetLabel {
    /// The raw label id (the `id` column; ScanNet200 ids index it).
    pub id: u32,
    /// The raw label (`"office chair"`).
    pub raw_category: String,
    /// The cleaned category.
    pub category: String,
    /// NYU40 class id, if mapped.
    pub nyu40_id: Option<u32>,
    /// NYU40 class name, if mapped.
    pub nyu40: Option<String>,
    /// mpcat40 name, if mapped.
    pub mpcat40: Option<String>,
}

/// ScanNet raw label -> NYU40 and mpcat40.
#[derive(Debug, Clone, Default)]
pub struct ScanNetLabels {
    by_raw: BTreeMap<String, ScanNetLabel>,
    by_normalized: BTreeMap<String, String>,
    raws_by_id: BTreeMap<u32, Vec<String>>,
}

impl ScanNetLabels {
    /// Loads `labels/scannetv2-labels.combined.tsv` of a data directory.
    pub fn load(data_dir: &Path) -> Result<Self, R2rError> {
        let path = labels_dir(data_dir).join("scannetv2-labels.combined.tsv");
        let text = std::fs::read_to_string(&path).map_err(|e| R2rError::io(&path, e))?;
        Self::parse(&path, &text)
    }

    /// Parses the content of a `scannetv2-labels.combined.tsv` (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, R2rError> {
        let table = Tsv::parse(path, text)?;
        let cols = table.columns(&["id", "raw_category", "category", "nyu40id", "nyu40class", "mpcat40"])?;
        let mut out = Self::default();
        for row in table.rows() {
            let id = table.number(row, cols[0])?.ok_or_else(|| table.error(row.line, "empty `id`"))?;
            let label = ScanNetLabel {
                id,
                raw_category: row.field(cols[1]).to_string(),
                category: row.field(cols[2]).to_string(),
                nyu40_id: table.number(row, cols[3])?,
                nyu40: Tsv::optional(row, cols[4]),
                mpcat40: Tsv::optional(row, cols[5]),
            };
            // Plural and variant spellings share their id (`towel`, `towels`; `couch cushion`, `cushion`).
            out.raws_by_id.entry(id).or_default().push(label.raw_category.clone());
            out.by_normalized.entry(normalize_label(&label.raw_category)).or_insert_with(|| label.raw_category.clone());
            if out.by_raw.insert(label.raw_category.clone(), label).is_some() {
                return Err(table.error(row.line, format!("raw category `{}` appears twice", row.field(cols[1]))));
            }
        }
        Ok(out)
    }

    /// The row of a raw label (exact, then after [`normalize_label`]).
    pub fn get(&self, raw: &str) -> Option<&ScanNetLabel> {
        self.by_raw.get(raw).or_else(|| self.by_normalized.get(&normalize_label(raw)).and_then(|k| self.by_raw.get(k)))
    }

    /// The rows of a raw label id, in file order: variant spellings share an id (id 39 is
    /// `couch cushion` and `cushion`), and ScanNet200's name of the id is one of them.
    pub fn with_id(&self, id: u32) -> impl Iterator<Item = &ScanNetLabel> {
        self.raws_by_id.get(&id).into_iter().flatten().filter_map(|r| self.by_raw.get(r))
    }

    /// All rows, by raw label.
    pub fn iter(&self) -> impl Iterator<Item = &ScanNetLabel> {
        self.by_raw.values()
    }
}

/// The detectors' class lists (`label_lists.json`, `esam_scannet_label_lists.json`,
/// `nyu_40_classes_enumerated.txt`).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelLists {
    /// The 20 ScanNet benchmark classes (mmdetection3d / ESAM order), with their NYU40 ids.
    pub scannet20: Vec<(String, u32)>,
    /// The 18 ScanNet detection classes of mmdetection3d, with their NYU40 ids.
    pub scannet18: Vec<(String, u32)>,
    /// ScanNet200 in the official order (`CLASS_LABELS_200`), with raw label ids.
    pub scannet200: Vec<(String, u32)>,
    /// ScanNet200 in ESAM's order: ESAM's predicted label `k` is `scannet200_esam[k]`. It swaps
    /// the official entries 1 and 2 (chair and floor) while keeping the ids 1, 2, 3 in place.
    pub scannet200_esam: Vec<(String, u32)>,
    /// The mpcat40 names by index (0 = `void` .. 41 = `unlabeled`).
    pub mpcat40: Vec<String>,
    /// The 40 NYU40 class names; id `k` is entry `k - 1`.
    pub nyu40: Vec<String>,
}

#[derive(Deserialize)]
struct LabelListsFile {
    scannet_det18_mmdet3d: NamedIds,
    scannet_seg20_mmdet3d_esam: NamedIds,
    mpcat40: Mpcat40List,
    scannet200_official: Official200,
}

#[derive(Deserialize)]
struct NamedIds {
    classes: Vec<String>,
    nyu40_ids: Vec<u32>,
}

#[derive(Deserialize)]
struct Mpcat40List {
    index: Vec<u32>,
    names: Vec<String>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Official200 {
    CLASS_LABELS_200: Vec<String>,
    VALID_CLASS_IDS_200: Vec<u32>,
}

#[derive(Deserialize)]
struct EsamFile {
    #[serde(rename = "ScanNet200SegDataset_")]
    scannet200: EsamList,
}

#[derive(Deserialize)]
struct EsamList {
    classes: Vec<String>,
    seg_valid_class_ids: Vec<u32>,
}

impl LabelLists {
    /// Loads the class lists of a data directory.
    pub fn load(data_dir: &Path) -> Result<Self, R2rError> {
        let dir = labels_dir(data_dir);
        let lists_path = dir.join("label_lists.json");
        let lists: LabelListsFile = read_json(&lists_path)?;
        let esam_path = dir.join("esam_scannet_label_lists.json");
        let esam: EsamFile = read_json(&esam_path)?;
        let nyu_path = dir.join("nyu_40_classes_enumerated.txt");
        let nyu_text = std::fs::read_to_string(&nyu_path).map_err(|e| R2rError::io(&nyu_path, e))?;
        let nyu40: Vec<String> =
            nyu_text.lines().map(str::trim).filter(|l| !l.is_empty()).map(str::to_string).collect();
        if nyu40.len() != 40 {
            return Err(R2rError::invalid(&nyu_path, format!("expected 40 class names, found {}", nyu40.len())));
        }
        let zip = |path: &Path, what: &str, names: Vec<String>, ids: Vec<u32>| {
            if names.len() != ids.len() {
                return Err(R2rError::invalid(path, format!("`{what}`: {} names but {} ids", names.len(), ids.len())));
            }
            Ok(names.into_iter().zip(ids).collect::<Vec<_>>())
        };
        let mp = lists.mpcat40;
        if mp.index.iter().enumerate().any(|(i, &k)| k as usize != i) || mp.index.len() != mp.names.len() {
            return Err(R2rError::invalid(&lists_path, "`mpcat40`: `index` must be 0, 1, 2, ... with one name each"));
        }
        Ok(Self {
            scannet20: zip(
                &lists_path,
                "scannet_seg20_mmdet3d_esam",
                lists.scannet_seg20_mmdet3d_esam.classes,
                lists.scannet_seg20_mmdet3d_esam.nyu40_ids,
            )?,
            scannet18: zip(
                &lists_path,
                "scannet_det18_mmdet3d",
                lists.scannet_det18_mmdet3d.classes,
                lists.scannet_det18_mmdet3d.nyu40_ids,
            )?,
            scannet200: zip(
                &lists_path,
                "scannet200_official",
                lists.scannet200_official.CLASS_LABELS_200,
                lists.scannet200_official.VALID_CLASS_IDS_200,
            )?,
            scannet200_esam: zip(
                &esam_path,
                "ScanNet200SegDataset_",
                esam.scannet200.classes,
                esam.scannet200.seg_valid_class_ids,
            )?,
            mpcat40: mp.names,
            nyu40,
        })
    }
}

/// A label table of the data directory: the shared TSV reader ([`TsvTable`]) plus the file's
/// name for errors and the field checks these tables need.
struct Tsv<'a> {
    path: PathBuf,
    table: TsvTable<'a>,
}

impl<'a> Tsv<'a> {
    fn parse(path: &Path, text: &'a str) -> Result<Self, R2rError> {
        let table = TsvTable::parse(text, None).map_err(|e| R2rError::invalid(path, e.to_string()))?;
        let width = table.header.len();
        if let Some(row) = table.rows.iter().find(|r| r.fields.len() > width) {
            return Err(R2rError::invalid(
                path,
                format!("line {}: {} fields, but the header has {width}", row.line, row.fields.len()),
            ));
        }
        Ok(Self { path: path.to_path_buf(), table })
    }

    fn rows(&self) -> &[TsvRow<'a>] {
        &self.table.rows
    }

    fn columns(&self, names: &[&str]) -> Result<Vec<usize>, R2rError> {
        names
            .iter()
            .map(|n| {
                self.table
                    .column(n)
                    .ok_or_else(|| R2rError::invalid(&self.path, format!("line 1: the header has no column `{n}`")))
            })
            .collect()
    }

    fn error(&self, line: usize, message: impl std::fmt::Display) -> R2rError {
        R2rError::invalid(&self.path, format!("line {line}: {message}"))
    }

    fn optional(row: &TsvRow<'_>, col: usize) -> Option<String> {
        Some(row.field(col)).filter(|s| !s.is_empty()).map(str::to_string)
    }

    fn number(&self, row: &TsvRow<'_>, col: usize) -> Result<Option<u32>, R2rError> {
        let s = row.field(col);
        if s.is_empty() {
            return Ok(None);
        }
        s.parse::<u32>().map(Some).map_err(|_| {
            self.error(row.line, format!("column `{}`: `{s}` is not a non-negative integer", self.table.header[col]))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MP: &str = "index\traw_category\tcategory\tcount\tnyuId\tnyu40id\tnyu40class\tmpcat40index\tmpcat40\r\n\
                      1\twall\twall\t7667\t21\t1\twall\t1\twall\r\n\
                      2\tsofa chair\tchair\t5\t\t5\tchair\t3\tchair\r\n";

    #[test]
    fn matterport_rows_parse_and_normalise() {
        let t = MatterportLabels::parse(Path::new("m.tsv"), MP).unwrap();
        assert_eq!(t.len(), 2);
        let l = t.get("Sofa#Chair").unwrap();
        assert_eq!(l.category, "chair");
        assert_eq!(l.nyu40_id, Some(5));
        assert_eq!(t.mpcat40_of("sofa_chair_2"), "chair");
        assert_eq!(t.mpcat40_of("gizmo"), UNKNOWN_CATEGORY);
    }

    #[test]
    fn tsv_errors_name_file_and_line() {
        let bad = MP.replace("\t5\tchair\t3", "\tfive\tchair\t3");
        let e = MatterportLabels::parse(Path::new("labels/m.tsv"), &bad).unwrap_err().to_string();
        assert!(
            e.contains("labels/m.tsv") && e.contains("line 3") && e.contains("nyu40id") && e.contains("five"),
            "{e}"
        );
        let missing = "index\traw_category\n1\twall\n";
        let e = MatterportLabels::parse(Path::new("m.tsv"), missing).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("`category`"), "{e}");
        let dup = format!("{MP}3\twall\twall\t1\t\t1\twall\t1\twall\n");
        let e = MatterportLabels::parse(Path::new("m.tsv"), &dup).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("twice"), "{e}");
    }
}
