//! `modelDescription.xml` generated from a [`Model`]'s info and variable table.

use std::fmt::Write;

use crate::model::Model;
use crate::variable::{check_table, Causality, Initial, Start, Variable};

/// The variable table of a model is invalid (duplicate name or value reference, start value of
/// the wrong type, illegal causality/variability pair).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid variable table: {0}")]
pub struct TableError(pub String);

/// Base units (SI exponents and factor) of the unit names our models use; other names are
/// declared without a `BaseUnit`.
fn base_unit(name: &str) -> Option<&'static str> {
    Some(match name {
        "m" => r#"m="1""#,
        "mm" => r#"m="1" factor="0.001""#,
        "s" => r#"s="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "mm/s" => r#"m="1" s="-1" factor="0.001""#,
        "m/s2" => r#"m="1" s="-2""#,
        "mm/s2" => r#"m="1" s="-2" factor="0.001""#,
        "rad" => r#"rad="1""#,
        "deg" => r#"rad="1" factor="0.017453292519943295""#,
        "rad/s" => r#"rad="1" s="-1""#,
        "deg/s" => r#"rad="1" s="-1" factor="0.017453292519943295""#,
        "kg" => r#"kg="1""#,
        "1" => "",
        _ => return None,
    })
}

/// Escapes text for an XML attribute value (also the SSP files naodrl writes).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

fn b(v: bool) -> &'static str {
    if v {
        "true"
    } else {
        "false"
    }
}

fn variable_xml(out: &mut String, v: &Variable) {
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{}\"",
        escape(&v.name),
        v.vr
    );
    if let Some(d) = &v.description {
        let _ = write!(out, " description=\"{}\"", escape(d));
    }
    let _ = write!(
        out,
        " causality=\"{}\" variability=\"{}\"",
        v.causality.name(),
        v.variability.name()
    );
    if let Some(i) = v.initial {
        let _ = write!(out, " initial=\"{}\"", i.name());
    }
    let element = match &v.enumeration {
        Some(_) => "Enumeration",
        None => v.var_type.name(),
    };
    let _ = write!(out, ">\n      <{element}");
    if let Some(e) = &v.enumeration {
        let _ = write!(out, " declaredType=\"{}\"", escape(&e.name));
    }
    if let Some(u) = &v.unit {
        let _ = write!(out, " unit=\"{}\"", escape(u));
    }
    for (name, bound) in [("min", v.min), ("max", v.max)] {
        match (bound, v.var_type) {
            (Some(x), crate::VarType::Real) => {
                let _ = write!(out, " {name}=\"{x:?}\"");
            }
            (Some(x), crate::VarType::Integer) if v.enumeration.is_none() => {
                let _ = write!(
                    out,
                    " {name}=\"{}\"",
                    x.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
                );
            }
            _ => {}
        }
    }
    match &v.start {
        Some(Start::Real(x)) => {
            let _ = write!(out, " start=\"{x:?}\"");
        }
        Some(Start::Integer(x)) => {
            let _ = write!(out, " start=\"{x}\"");
        }
        Some(Start::Boolean(x)) => {
            let _ = write!(out, " start=\"{}\"", b(*x));
        }
        Some(Start::String(x)) => {
            let _ = write!(out, " start=\"{}\"", escape(x));
        }
        None => {}
    }
    out.push_str("/>\n    </ScalarVariable>\n");
}

/// The complete `modelDescription.xml` of `M` (fmiVersion 2.0, co-simulation), with units,
/// default experiment, truthful capability flags and the model structure.
pub fn model_description<M: Model>() -> Result<String, TableError> {
    describe::<M>(M::variables())
}

/// [`model_description`] with other start values for some parameters (what an FMU that
/// carries a [`crate::START_VALUES_FILE`] declares).
pub fn model_description_with<M: Model>(
    starts: &[(String, crate::Start)],
) -> Result<String, TableError> {
    describe::<M>(crate::defaults::with_starts(M::variables(), starts)?)
}

fn describe<M: Model>(vars: Vec<crate::Variable>) -> Result<String, TableError> {
    let info = M::info();
    check_table(&vars).map_err(TableError)?;
    let mut out = String::with_capacity(4096);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" \
         author=\"{}\" version=\"{}\" generationTool=\"{}\" variableNamingConvention=\"flat\" \
         numberOfEventIndicators=\"0\">",
        escape(&info.name),
        escape(&info.guid),
        escape(&info.description),
        escape(&info.author),
        escape(&info.version),
        escape(&info.generation_tool),
    );
    let caps = M::CAPABILITIES;
    let _ = writeln!(
        out,
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"{}\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"{}\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"{}\" canSerializeFMUstate=\"{}\" providesDirectionalDerivative=\"false\"/>",
        escape(&info.identifier),
        b(caps.variable_step_size),
        b(caps.only_one_instance_per_process),
        b(caps.get_and_set_state),
        b(caps.get_and_set_state && caps.serialize_state),
    );
    let mut units: Vec<&str> = vars.iter().filter_map(|v| v.unit.as_deref()).collect();
    units.sort_unstable();
    units.dedup();
    if !units.is_empty() {
        out.push_str("  <UnitDefinitions>\n");
        for u in units {
            match base_unit(u) {
                Some(base) => {
                    let _ = writeln!(
                        out,
                        "    <Unit name=\"{}\">\n      <BaseUnit {base}/>\n    </Unit>",
                        escape(u)
                    );
                }
                None => {
                    let _ = writeln!(out, "    <Unit name=\"{}\"/>", escape(u));
                }
            }
        }
        out.push_str("  </UnitDefinitions>\n");
    }
    let mut enums: Vec<&crate::EnumType> =
        vars.iter().filter_map(|v| v.enumeration.as_ref()).collect();
    enums.sort_by(|a, b| a.name.cmp(&b.name));
    enums.dedup_by(|a, b| a.name == b.name);
    if !enums.is_empty() {
        out.push_str("  <TypeDefinitions>\n");
        for e in enums {
            let _ = writeln!(
                out,
                "    <SimpleType name=\"{}\">\n      <Enumeration>",
                escape(&e.name)
            );
            for (k, item) in e.items.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "        <Item name=\"{}\" value=\"{}\"/>",
                    escape(item),
                    k + 1
                );
            }
            out.push_str("      </Enumeration>\n    </SimpleType>\n");
        }
        out.push_str("  </TypeDefinitions>\n");
    }
    out.push_str("  <LogCategories>\n");
    for (name, description) in crate::log::CATEGORIES {
        let _ = writeln!(
            out,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(description)
        );
    }
    out.push_str("  </LogCategories>\n");
    if let Some(d) = info.default_experiment {
        let _ = writeln!(
            out,
            "  <DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\" stepSize=\"{:?}\"/>",
            d.start_time, d.stop_time, d.step_size
        );
    }
    out.push_str("  <ModelVariables>\n");
    for (i, v) in vars.iter().enumerate() {
        let _ = writeln!(out, "    <!-- index {} -->", i + 1);
        variable_xml(&mut out, v);
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let initial_unknowns: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Approx | Initial::Calculated))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i + 1)
        .collect();
    // In co-simulation an output is computed in fmi2DoStep and no output depends directly on
    // an input within a step: `dependencies=""` says so, so masters see no algebraic loop. The
    // initial unknowns keep the default (they may depend on every parameter).
    for (tag, list, deps) in [
        ("Outputs", outputs, " dependencies=\"\""),
        ("InitialUnknowns", initial_unknowns, ""),
    ] {
        if list.is_empty() {
            continue;
        }
        let _ = writeln!(out, "    <{tag}>");
        for i in list {
            let _ = writeln!(out, "      <Unknown index=\"{i}\"{deps}/>");
        }
        let _ = writeln!(out, "    </{tag}>");
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_markup() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    #[test]
    fn known_units_have_base_units() {
        assert_eq!(base_unit("mm"), Some(r#"m="1" factor="0.001""#));
        assert_eq!(base_unit("furlong"), None);
    }
}
