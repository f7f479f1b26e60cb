//! Ablations: one scenario run under a list of variants, each switching some plant or
//! controller parameters, and a table of each scheme's final performance and time to
//! threshold per variant, against the first scheme.
//!
//! An ablation file names its base scenario and the schemes to run, then the variants:
//!
//! ```toml
//! base = "kicking-2d.toml"          # relative to this file
//! schemes = ["Ind", "CoSh-SrcHQ", "NeASh-SrcHQ"]
//!
//! [[variant]]
//! name = "authors-2d"               # the base as it is
//!
//! [[variant]]
//! name = "push against the bearing"
//! plant = { push_reference = "bearing" }
//! params = { draws = "synchronized" }   # applied to every scheme
//! ```
//!
//! `naodrl run FILE --out DIR` runs each variant into `DIR/<k>-<slug>/` (the usual files of a
//! run) and writes `DIR/ablation.md` and `DIR/ablation.json`.

use std::path::Path;

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

use crate::args::RunArgs;
use crate::report::Summary;
use crate::runner;
use crate::scenario::{Params, Scenario};

/// One variant of an ablation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Its name in the table.
    pub name: String,
    /// Plant parameters set on top of the base scenario's `[plant]`.
    #[serde(default)]
    pub plant: Params,
    /// Controller parameters set on top of every scheme's `params`.
    #[serde(default)]
    pub params: Params,
}

/// An ablation file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ablation {
    /// The base scenario, relative to the ablation file.
    pub base: String,
    /// The base's schemes to run (all when empty); the first is the one the others are
    /// compared with.
    #[serde(default)]
    pub schemes: Vec<String>,
    /// The variants, in table order.
    #[serde(rename = "variant")]
    pub variants: Vec<Variant>,
    /// The file's text, which the variants' errors point into.
    #[serde(skip)]
    pub text: String,
}

/// One row of `ablation.json`: a scheme under a variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AblationRow {
    /// Variant name.
    pub variant: String,
    /// Scheme name.
    pub scheme: String,
    /// Mean final performance and its standard error.
    pub final_mean: f64,
    /// Standard error of the final performance.
    pub final_se: f64,
    /// Final performance minus the first scheme's, and the standard error of the difference.
    pub final_gain: f64,
    /// Standard error of `final_gain` (independent runs: sqrt(se_a^2 + se_b^2)).
    pub final_gain_se: f64,
    /// The authors' time to threshold (run-averaged curve), if reached.
    pub time_to_threshold: Option<u32>,
    /// Its bootstrap standard error.
    pub time_to_threshold_se: Option<f64>,
    /// Time to threshold over the first scheme's, when both reach it.
    pub time_ratio: Option<f64>,
}

/// Whether the file at `path` is an ablation (it has `base` and `[[variant]]`).
pub fn is_ablation(path: &Path) -> anyhow::Result<bool> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading scenario {}", path.display()))?;
    let table: toml::Table = toml::from_str(&text).with_context(|| path.display().to_string())?;
    Ok(table.contains_key("base") && table.contains_key("variant"))
}

impl Ablation {
    /// Reads an ablation file.
    pub fn load(path: &Path) -> anyhow::Result<Ablation> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading ablation {}", path.display()))?;
        let mut a: Ablation =
            toml::from_str(&text).with_context(|| format!("ablation {}", path.display()))?;
        a.text = text;
        if a.variants.is_empty() {
            bail!("ablation {} has no [[variant]]", path.display());
        }
        Ok(a)
    }

    /// The base scenario under `variant`: its parameters set over the base's, each checked
    /// as a scenario file's key is; an error names the variant and its line in the ablation
    /// file.
    pub fn scenario(&self, base: &Scenario, variant: &Variant) -> anyhow::Result<Scenario> {
        let mut s = base.clone();
        s.name = format!("{} / {}", base.name, variant.name);
        let set = |s: &mut Scenario| -> anyhow::Result<()> {
            s.set_plant(&variant.plant, Some(&self.text))?;
            for k in 0..s.schemes.len() {
                s.set_scheme_params(k, &variant.params, Some(&self.text))?;
            }
            Ok(())
        };
        set(&mut s).with_context(|| format!("variant \"{}\"", variant.name))?;
        Ok(s)
    }
}

/// A variant's directory name: its index and its name in lower-case words.
fn slug(k: usize, name: &str) -> String {
    let words: Vec<String> = name
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_ascii_lowercase)
        .collect();
    format!("{k:02}-{}", words.join("-"))
}

/// One variant ready to run: its directory name under the output directory, its name in
/// the table, and the base scenario under it.
pub struct VariantScenario {
    /// `<k>-<slug>`.
    pub dir: String,
    /// The variant's name.
    pub name: String,
    /// The base scenario with the variant's parameters.
    pub scenario: Scenario,
}

/// The run arguments of every variant (the ablation's schemes unless `--schemes` names
/// others) and the variants' scenarios, in table order.
pub fn variants(args: &RunArgs) -> anyhow::Result<(RunArgs, Vec<VariantScenario>)> {
    let ablation = Ablation::load(&args.scenario)?;
    let dir = args.scenario.parent().unwrap_or(Path::new("."));
    let base_path = dir.join(&ablation.base);
    let base = Scenario::load(&base_path)?;
    let mut args_for = RunArgs::clone(args);
    if args_for.plan.schemes.is_empty() {
        args_for.plan.schemes = ablation.schemes.clone();
    }
    let variants = ablation
        .variants
        .iter()
        .enumerate()
        .map(|(k, variant)| {
            Ok(VariantScenario {
                dir: slug(k, &variant.name),
                name: variant.name.clone(),
                scenario: ablation
                    .scenario(&base, variant)
                    .with_context(|| format!("ablation {}", args.scenario.display()))?,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((args_for, variants))
}

/// `naodrl run` on an ablation file.
pub fn run(args: &RunArgs) -> anyhow::Result<Vec<AblationRow>> {
    let (args_for, variants) = variants(args)?;
    let mut rows = Vec::new();
    for (k, variant) in variants.into_iter().enumerate() {
        eprintln!("== variant {}: {}", k, variant.name);
        let plan = runner::plan(&args_for, variant.scenario, &args.out.join(&variant.dir))?;
        let summary = runner::run(&plan)?;
        let first = args_for.plan.schemes.first().map(String::as_str);
        rows.extend(rows_of(&variant.name, &summary, first));
    }
    eprintln!("{}", write_tables(&args.out, &rows, &args.scenario)?);
    Ok(rows)
}

/// Writes `ablation.md` and `ablation.json` into `out` and returns the markdown; `file` is
/// the ablation file as the command line named it (the markdown's title).
pub fn write_tables(out: &Path, rows: &[AblationRow], file: &Path) -> anyhow::Result<String> {
    let md = markdown(rows, file);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join("ablation.md"), &md)?;
    std::fs::write(
        out.join("ablation.json"),
        serde_json::to_string_pretty(rows)? + "\n",
    )?;
    Ok(md)
}

/// The rows of one variant's summary, compared with the scheme `first` (default: the
/// summary's first).
pub fn rows_of(variant: &str, summary: &Summary, first: Option<&str>) -> Vec<AblationRow> {
    let named = first.and_then(|n| summary.schemes.iter().find(|s| s.name == n));
    let Some(first) = named.or(summary.schemes.first()) else {
        return Vec::new();
    };
    summary
        .schemes
        .iter()
        .map(|s| AblationRow {
            variant: variant.to_string(),
            scheme: s.name.clone(),
            final_mean: s.final_mean,
            final_se: s.final_se,
            final_gain: s.final_mean - first.final_mean,
            final_gain_se: s.final_se.hypot(first.final_se),
            time_to_threshold: s.curve_time_to_threshold,
            time_to_threshold_se: s.curve_time_to_threshold_se,
            time_ratio: match (s.curve_time_to_threshold, first.curve_time_to_threshold) {
                (Some(a), Some(b)) if b > 0 => Some(f64::from(a) / f64::from(b)),
                _ => None,
            },
        })
        .collect()
}

/// `ablation.md`: one row per variant and scheme.
pub fn markdown(rows: &[AblationRow], file: &Path) -> String {
    let mut out = format!(
        "# Ablation `{}`\n\nFinal performance (mean ± SE over runs), its gain over the first \
         scheme (± SE of the difference), the authors' time to threshold (± bootstrap SE) and \
         its ratio to the first scheme's.\n\n| Variant | Scheme | Final | Gain | Time to \
         threshold | Time ratio |\n|---|---|---|---|---|---|\n",
        file.display()
    );
    for r in rows {
        let time = match (r.time_to_threshold, r.time_to_threshold_se) {
            (Some(t), Some(se)) => format!("{t} ± {se:.0}"),
            (Some(t), None) => t.to_string(),
            (None, _) => "not reached".into(),
        };
        let ratio = r.time_ratio.map_or("—".into(), |x| format!("{x:.2}"));
        out.push_str(&format!(
            "| {} | {} | {:.2} ± {:.2} | {:+.2} ± {:.2} | {time} | {ratio} |\n",
            r.variant, r.scheme, r.final_mean, r.final_se, r.final_gain, r.final_gain_se
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Value;

    /// The shipped kicking scenario, the base of the tests' variants.
    fn base() -> Scenario {
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/kicking-2d.toml"))
            .unwrap()
    }

    /// An ablation of the base with one variant, written as `text`.
    fn one_variant(text: &str) -> (Ablation, Variant) {
        let text = format!("base = \"k.toml\"\n[[variant]]\n{text}");
        let mut a: Ablation = toml::from_str(&text).unwrap();
        a.text = text;
        let v = a.variants[0].clone();
        (a, v)
    }

    #[test]
    fn a_variant_sets_plant_and_scheme_parameters_on_the_base() {
        let base = base();
        let (a, v) = one_variant(
            "name = \"bearing\"\nplant = { push_reference = \"bearing\" }\nparams = { alpha = 0.1 }",
        );
        let s = a.scenario(&base, &v).unwrap();
        assert_eq!(s.name, "kicking-2d / bearing");
        assert_eq!(
            s.plant["model"].get_ref(),
            &Value::Text("authors-2d".into())
        );
        assert_eq!(
            s.plant["push_reference"].get_ref(),
            &Value::Text("bearing".into())
        );
        for scheme in &s.schemes {
            assert_eq!(scheme.params["alpha"].get_ref(), &Value::Real(0.1));
        }
        assert_eq!(s.schemes[0].params["dec"].get_ref(), &Value::Real(15.0));
        // A typo in a variant is caught like one in a scenario, at its line in the ablation.
        let (a, bad) = one_variant("name = \"typo\"\n\nplant = { push_referense = \"bearing\" }");
        let e = format!("{:#}", a.scenario(&base, &bad).unwrap_err());
        assert!(
            e.contains("typo") && e.contains("push_referense") && e.contains("line 5"),
            "{e}"
        );
        let (a, bad) = one_variant("name = \"range\"\nparams = { alpha = 7.0 }");
        let e = format!("{:#}", a.scenario(&base, &bad).unwrap_err());
        assert!(e.contains("line 4") && e.contains("alpha"), "{e}");
    }

    #[test]
    fn rows_compare_with_the_first_scheme() {
        let line = |name: &str, mean: f64, se: f64, t: Option<u32>| crate::report::SchemeSummary {
            name: name.into(),
            final_mean: mean,
            final_se: se,
            time_to_threshold_mean: None,
            time_to_threshold_se: None,
            runs_reaching_threshold: 0,
            curve_time_to_threshold: t,
            curve_time_to_threshold_se: t.map(|_| 10.0),
            wall_s: 0.0,
        };
        let summary = Summary {
            scenario: "k".into(),
            metric: crate::report::stats::tests::higher("m", 40.0, 200),
            episodes: 2000,
            runs: 25,
            schemes: vec![
                line("Ind", 40.0, 3.0, Some(1600)),
                line("NeASh", 54.0, 4.0, Some(800)),
                line("CoSh", 45.0, 1.0, None),
            ],
        };
        let rows = rows_of("v", &summary, None);
        assert_eq!(rows[0].final_gain, 0.0);
        assert_eq!((rows[1].final_gain, rows[1].final_gain_se), (14.0, 5.0));
        assert_eq!(rows[1].time_ratio, Some(0.5));
        assert_eq!(rows[2].time_ratio, None);
        let md = markdown(&rows, Path::new("a.toml"));
        assert!(
            md.contains("| v | NeASh | 54.00 ± 4.00 | +14.00 ± 5.00 | 800 ± 10 | 0.50 |"),
            "{md}"
        );
        assert_eq!(
            slug(3, "Push: against the bearing!"),
            "03-push-against-the-bearing"
        );
    }

    #[test]
    fn every_shipped_ablation_names_real_schemes_and_parameters() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") && is_ablation(&path).unwrap() {
                let a = Ablation::load(&path).unwrap();
                let base = Scenario::load(&dir.join(&a.base)).unwrap();
                for v in &a.variants {
                    let s = a.scenario(&base, v).unwrap();
                    s.select(&a.schemes).unwrap();
                }
                n += 1;
            }
        }
        assert!(n >= 1);
    }
}
