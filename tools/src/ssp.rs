//! `naodrl export-ssp`: the closed loop as an SSP 1.0 file, so any SSP importer (fmpy's
//! `simulate_ssp`, OMSimulator, ...) can run our experiment without our master.
//!
//! The file is a zip of `SystemStructure.ssd` and `resources/{DrlController,NaoPlant}.fmu`.
//! The system has two components, `controller` and `plant`. Their connectors are every input
//! and output of the models' own variable tables, so the SSD cannot drift from the
//! modelDescription.xml that [`experiment::pack`] generates from the same tables. Connections join
//! each input to the output of the same name on the other component (plant `rho` ...
//! `done`, `truncated` and `rolling` to the controller, controller `vx`, `vy`, `vtheta` to the plant); an
//! input without a partner is an error, not a silently open loop, except the controller's
//! `truncated` against a plant without one (then every end is terminal, as in the master). The scheme's parameters are the runner's
//! for run 0 ([`experiment::runner::job::controller_params`], [`experiment::runner::job::plant_params`]),
//! inline as ssv ParameterSets in each component's ParameterBindings, typed by the variable
//! table (a Real written `29` in TOML is still an `ssv:Real`). `policy_out` is left out: it
//! names a file of the runner's output directory, which an SSP importer does not have.
//!
//! The same values are also the FMUs' own: the two FMUs inside the file are packed with them
//! as start values (in their modelDescription.xml and in `resources/start-values.txt`, which
//! the binaries apply at instantiation), so a master that reads the bindings but does not
//! apply them (fmpy's `simulate_ssp`) still runs the chosen scheme, unpatched.
//!
//! A master that steps both components and then exchanges values (Jacobi, as fmpy does) gives
//! the loop one control period of command latency on top of what our Gauss-Seidel master
//! ([`experiment::master`]) sees; learning still works, a little slower.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use drl_controller::ControllerModel;
use fmi2::{xml_escape, Causality, Model, Start, VarType, Variable};
use plant_fmu::PlantModel;
use zip::write::SimpleFileOptions;

use crate::cli::Via;
use experiment::runner::job::{controller_params, plant_params};
use experiment::runner::{Job, Plan};
use experiment::scenario::{find_parameter, Scenario, Value};

/// Inputs that may stay open against a plant without the output: the controller's
/// `truncated` keeps its start value (false: every end is terminal), and so does its
/// `rolling` (false: every step learns).
const OPTIONAL_INPUTS: [&str; 2] = ["truncated", "rolling"];

/// The component names inside the SSD (and the prefixes of fmpy's `parameter_set` names).
pub const CONTROLLER: &str = "controller";
/// See [`CONTROLLER`].
pub const PLANT: &str = "plant";

/// Writes the closed loop of `scheme` (default: the scenario's first) as an SSP file, and
/// prints its path.
pub fn export_ssp(scenario: &Path, scheme: Option<&str>, out: &Path) -> anyhow::Result<()> {
    let scenario = Scenario::load(scenario)?;
    let index = match scheme {
        Some(name) => scenario.scheme_index(name)?,
        None => 0,
    };
    let ssd = system_structure(&scenario, index)?;
    let [controller, plant] = components(&scenario, index)?;
    let fmus = tempfile::tempdir().context("creating a temporary directory")?;
    let packed =
        experiment::pack::pack_configured(fmus.path(), &controller.starts()?, &plant.starts()?)?;
    write_ssp(out, &ssd, &packed)?;
    println!("{}", out.display());
    Ok(())
}

/// The zip: the SSD first (deflated), then the FMUs stored as they are (already compressed).
fn write_ssp(out: &Path, ssd: &str, fmus: &[PathBuf]) -> anyhow::Result<()> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated =
        SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    zip.start_file("SystemStructure.ssd", deflated)?;
    zip.write_all(ssd.as_bytes())?;
    for fmu in fmus {
        let name = fmu
            .file_name()
            .context("a packed FMU has a file name")?
            .to_string_lossy();
        let bytes = std::fs::read(fmu).with_context(|| format!("reading {}", fmu.display()))?;
        zip.start_file(format!("resources/{name}"), stored)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()
        .with_context(|| format!("finishing {}", out.display()))?;
    Ok(())
}

/// One component of the system: its name, FMU and variable table, and its parameters.
struct Component {
    name: &'static str,
    fmu: &'static str,
    vars: Vec<Variable>,
    params: Vec<(String, Value)>,
}

impl Component {
    /// The parameters as start values typed by the variable table (an Enumeration's item by
    /// its value).
    fn starts(&self) -> anyhow::Result<Vec<(String, Start)>> {
        self.params
            .iter()
            .map(|(name, value)| {
                let var =
                    find_parameter(&self.vars, self.name, name).map_err(anyhow::Error::msg)?;
                let start = match (value, &var.enumeration) {
                    (Value::Text(item), Some(e)) => Start::Integer(
                        e.value_of(item)
                            .with_context(|| format!("{} {name}: no item \"{item}\"", self.name))?,
                    ),
                    (Value::Text(s), None) => Start::String(s.clone()),
                    (Value::Real(x), _) => Start::Real(*x),
                    (Value::Int(i), _) => Start::Integer(
                        i32::try_from(*i).with_context(|| format!("{} {name}", self.name))?,
                    ),
                    (Value::Bool(b), _) => Start::Boolean(*b),
                };
                Ok((name.clone(), start))
            })
            .collect()
    }
}

/// The two components of scheme `scheme` (an index into the scenario), run 0.
fn components(scenario: &Scenario, scheme: usize) -> anyhow::Result<[Component; 2]> {
    if scenario.schemes.get(scheme).is_none() {
        bail!("scheme index {scheme} is out of range");
    }
    let plan = Plan {
        scenario: scenario.clone(),
        schemes: vec![scheme],
        runs: 1,
        episodes: scenario.episodes,
        seed: scenario.seed,
        via: Via::Native,
        jobs: 1,
        out: PathBuf::new(),
        resume: false,
        checkpoint_every: 0,
        telemetry: None,
        progress: false,
    };
    let job = Job { scheme, run: 0 };
    Ok([
        Component {
            name: CONTROLLER,
            fmu: "resources/DrlController.fmu",
            vars: ControllerModel::variables(),
            params: controller_params(&plan, &job)
                .into_iter()
                .filter(|(name, _)| name != "policy_out")
                .collect(),
        },
        Component {
            name: PLANT,
            fmu: "resources/NaoPlant.fmu",
            vars: PlantModel::variables(),
            params: plant_params(&plan, &job),
        },
    ])
}

/// `SystemStructure.ssd` for scheme `scheme` (an index into the scenario), run 0.
pub fn system_structure(scenario: &Scenario, scheme: usize) -> anyhow::Result<String> {
    let Some(spec) = scenario.schemes.get(scheme) else {
        bail!("scheme index {scheme} is out of range");
    };
    let components = components(scenario, scheme)?;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"{}\" generationTool=\"naodrl\">",
        xml_escape(&format!("{} {}", scenario.name, spec.name))
    );
    let _ = writeln!(
        x,
        "  <ssd:System name=\"{}\">",
        xml_escape(&fmi2::items::name(&scenario.task))
    );
    x.push_str("    <ssd:Elements>\n");
    for c in &components {
        component_xml(&mut x, c)?;
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (from, to) in [
        (&components[1], &components[0]),
        (&components[0], &components[1]),
    ] {
        for input in to.vars.iter().filter(|v| v.causality == Causality::Input) {
            let Some(output) = from
                .vars
                .iter()
                .find(|v| v.causality == Causality::Output && v.name == input.name)
            else {
                if OPTIONAL_INPUTS.contains(&input.name.as_str()) {
                    continue;
                }
                bail!(
                    "{} input {} has no {} output to connect",
                    to.name,
                    input.name,
                    from.name
                );
            };
            if output.var_type != input.var_type {
                bail!(
                    "{} {} and {} {} differ in type",
                    from.name,
                    output.name,
                    to.name,
                    input.name
                );
            }
            let _ = writeln!(
                x,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" \
                 endElement=\"{}\" endConnector=\"{}\"/>",
                from.name,
                xml_escape(&output.name),
                to.name,
                xml_escape(&input.name)
            );
        }
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    x.push_str("  <ssd:DefaultExperiment startTime=\"0\"/>\n");
    x.push_str("</ssd:SystemStructureDescription>\n");
    Ok(x)
}

/// A component: its connectors and its parameter binding.
fn component_xml(x: &mut String, c: &Component) -> anyhow::Result<()> {
    let _ = writeln!(
        x,
        "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">",
        c.name, c.fmu
    );
    x.push_str("        <ssd:Connectors>\n");
    for v in &c.vars {
        let kind = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            _ => continue,
        };
        let _ = writeln!(
            x,
            "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>",
            xml_escape(&v.name),
            v.var_type.name()
        );
    }
    x.push_str("        </ssd:Connectors>\n        <ssd:ParameterBindings>\n");
    x.push_str("          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
    let _ = writeln!(
        x,
        "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">\n                <ssv:Parameters>",
        c.name
    );
    for (name, value) in &c.params {
        let var = find_parameter(&c.vars, c.name, name).map_err(anyhow::Error::msg)?;
        if let (Some(e), Value::Text(item)) = (&var.enumeration, value) {
            if e.value_of(item).is_none() {
                bail!(
                    "{} {name}: \"{item}\" is not one of {}",
                    c.name,
                    e.items.join(", ")
                );
            }
            let _ = writeln!(
                x,
                "                  <ssv:Parameter name=\"{}\"><ssv:Enumeration value=\"{}\"/></ssv:Parameter>",
                xml_escape(name),
                xml_escape(item)
            );
            continue;
        }
        let _ = writeln!(
            x,
            "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
            xml_escape(name),
            var.var_type.name(),
            xml_escape(
                &typed_value(var.var_type, value).with_context(|| format!("{} {name}", c.name))?
            )
        );
    }
    x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
    x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n");
    x.push_str("        </ssd:ParameterBindings>\n      </ssd:Component>\n");
    Ok(())
}

/// A value as the xs type of `ty` spells it (xs:double, xs:int, xs:boolean, xs:string).
fn typed_value(ty: VarType, value: &Value) -> anyhow::Result<String> {
    Ok(match (ty, value) {
        (VarType::Real, Value::Real(r)) if r.is_finite() => format!("{r:?}"),
        (VarType::Real, Value::Int(i)) => format!("{:?}", *i as f64),
        (VarType::Integer, Value::Int(i)) => i32::try_from(*i)
            .context("out of the Integer range")?
            .to_string(),
        (VarType::Boolean, Value::Bool(b)) => b.to_string(),
        (VarType::String, Value::Text(s)) => s.clone(),
        _ => bail!("{value:?} is not a {}", ty.name()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kicking() -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/kicking-2d.toml");
        Scenario::load(&path).unwrap()
    }

    fn neash(s: &Scenario) -> usize {
        s.scheme_index("NeASh-SrcHQ").unwrap()
    }

    #[test]
    fn the_loop_is_closed_both_ways() {
        let s = kicking();
        let ssd = system_structure(&s, neash(&s)).unwrap();
        let to_controller = ssd.matches("startElement=\"plant\"").count();
        let to_plant = ssd.matches("startElement=\"controller\"").count();
        assert_eq!((to_controller, to_plant), (10, 3), "{ssd}");
        let ends = ["done", "truncated", "rolling"];
        for name in experiment::master::SIGNALS.iter().chain(&ends) {
            assert!(ssd.contains(&format!(
                "startElement=\"plant\" startConnector=\"{name}\" endElement=\"controller\" \
                 endConnector=\"{name}\""
            )));
        }
        assert!(ssd.contains("<ssd:Connector name=\"done\" kind=\"output\"><ssc:Boolean/>"));
        assert!(ssd.contains("<ssd:Connector name=\"updates\" kind=\"output\"><ssc:Integer/>"));
        assert!(ssd.contains("<ssd:Connector name=\"vx\" kind=\"input\"><ssc:Real/>"));
    }

    #[test]
    fn parameters_are_the_runners_typed_by_the_table() {
        let s = kicking();
        let ssd = system_structure(&s, neash(&s)).unwrap();
        // dec = 29.0 and neash_rho = 25.0 in the file; max_episodes and the Enumerations by the runner.
        for p in [
            "name=\"dec\"><ssv:Real value=\"29.0\"/>",
            "name=\"neash_rho\"><ssv:Real value=\"25.0\"/>",
            "name=\"scheme\"><ssv:Enumeration value=\"NeASh\"/>",
            "name=\"source\"><ssv:Enumeration value=\"kicking-hq\"/>",
            "name=\"max_episodes\"><ssv:Integer value=\"2000\"/>",
            "name=\"noise\"><ssv:Real value=\"0.01\"/>",
        ] {
            assert!(ssd.contains(p), "{p} missing in\n{ssd}");
        }
        assert!(!ssd.contains("policy_out"));
        // Both components get a seed, and they differ (the runner's roles).
        let seeds: Vec<&str> = ssd
            .match_indices("name=\"seed\"><ssv:Integer value=\"")
            .map(|(i, m)| ssd[i + m.len()..].split('"').next().unwrap())
            .collect();
        assert_eq!(seeds.len(), 2);
        assert_ne!(seeds[0], seeds[1]);
    }

    #[test]
    fn values_are_spelt_as_xml_schema_types() {
        assert_eq!(typed_value(VarType::Real, &Value::Int(29)).unwrap(), "29.0");
        assert_eq!(
            typed_value(VarType::Real, &Value::Real(0.01)).unwrap(),
            "0.01"
        );
        assert_eq!(
            typed_value(VarType::Boolean, &Value::Bool(false)).unwrap(),
            "false"
        );
        assert!(typed_value(VarType::Integer, &Value::Int(1 << 40)).is_err());
        assert!(typed_value(VarType::Real, &Value::Real(f64::NAN)).is_err());
        assert!(typed_value(VarType::Integer, &Value::Text("3".into())).is_err());
        assert_eq!(xml_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }

    #[test]
    fn an_out_of_range_scheme_is_an_error() {
        let s = kicking();
        assert!(system_structure(&s, s.schemes.len()).is_err());
    }
}
