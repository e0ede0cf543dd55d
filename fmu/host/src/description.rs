//! The parts of `modelDescription.xml` a co-simulation master needs: the instantiation token,
//! the co-simulation model identifier and capabilities, and the variables by name.

use std::collections::BTreeMap;

/// One model variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    /// The element name: "Float64", "UInt64", "Boolean", "String", …
    pub kind: String,
    pub causality: String,
    /// Value references of the structural parameters giving the array dimensions (empty for
    /// scalars; fixed-size dimensions are not used by fdem FMUs and are refused).
    pub dimensions: Vec<u32>,
}

/// What a master reads from `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub instantiation_token: String,
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub variables: BTreeMap<String, Variable>,
}

impl ModelDescription {
    /// Parses the XML text; `origin` names the file in errors.
    pub fn parse(text: &str, origin: &str) -> Result<ModelDescription, String> {
        let doc = roxmltree::Document::parse(text).map_err(|e| format!("{origin}: {e}"))?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(format!(
                "{origin}: the root element is not fmiModelDescription"
            ));
        }
        let attr = |n: roxmltree::Node, a: &str| -> Result<String, String> {
            n.attribute(a).map(str::to_owned).ok_or_else(|| {
                format!(
                    "{origin}: <{}> lacks the attribute {a}",
                    n.tag_name().name()
                )
            })
        };
        let fmi_version = attr(root, "fmiVersion")?;
        if !fmi_version.starts_with("3.") {
            return Err(format!(
                "{origin}: fmiVersion = \"{fmi_version}\"; this host runs FMI 3.0 FMUs only"
            ));
        }
        let cs = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .ok_or_else(|| format!("{origin}: not a co-simulation FMU (no <CoSimulation>)"))?;
        let flag = |a: &str| cs.attribute(a) == Some("true");
        let mut variables = BTreeMap::new();
        if let Some(mv) = root.children().find(|n| n.has_tag_name("ModelVariables")) {
            for v in mv.children().filter(|n| n.is_element()) {
                let name = attr(v, "name")?;
                let vr = attr(v, "valueReference")?;
                let value_reference = vr.parse().map_err(|_| {
                    format!("{origin}: variable {name}: valueReference \"{vr}\" is not a UInt32")
                })?;
                let mut dimensions = vec![];
                for d in v.children().filter(|n| n.has_tag_name("Dimension")) {
                    let Some(r) = d.attribute("valueReference") else {
                        return Err(format!(
                            "{origin}: variable {name}: a fixed-size <Dimension> (this host sizes arrays by structural parameters only)"
                        ));
                    };
                    dimensions.push(r.parse().map_err(|_| {
                        format!("{origin}: variable {name}: dimension reference \"{r}\" is not a UInt32")
                    })?);
                }
                let var = Variable {
                    name: name.clone(),
                    value_reference,
                    kind: v.tag_name().name().to_owned(),
                    causality: v.attribute("causality").unwrap_or("local").to_owned(),
                    dimensions,
                };
                variables.insert(name, var);
            }
        }
        Ok(ModelDescription {
            fmi_version,
            model_name: attr(root, "modelName")?,
            instantiation_token: attr(root, "instantiationToken")?,
            model_identifier: attr(cs, "modelIdentifier")?,
            can_get_and_set_fmu_state: flag("canGetAndSetFMUState"),
            can_serialize_fmu_state: flag("canSerializeFMUState"),
            variables,
        })
    }

    /// The variable `name` of element `kind` and causality `causality`, or an error naming
    /// what the FMU offers instead.
    pub fn variable(&self, name: &str, kind: &str, causality: &str) -> Result<&Variable, String> {
        let v = self.variables.get(name).ok_or_else(|| {
            format!(
                "FMU {} has no variable \"{name}\" (it has: {})",
                self.model_name,
                self.variables
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        if v.kind != kind || v.causality != causality {
            return Err(format!(
                "FMU {}: variable \"{name}\" is a {} {}, expected a {kind} {causality}",
                self.model_name, v.kind, v.causality
            ));
        }
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
  <CoSimulation modelIdentifier="lib" canGetAndSetFMUState="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" start="3"/>
    <Float64 name="p" valueReference="10" causality="output"><Dimension valueReference="1"/></Float64>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_token_identifier_and_arrays() {
        let md = ModelDescription::parse(XML, "x.xml").unwrap();
        assert_eq!(md.instantiation_token, "{t}");
        assert_eq!(md.model_identifier, "lib");
        assert!(md.can_get_and_set_fmu_state && !md.can_serialize_fmu_state);
        let p = md.variable("p", "Float64", "output").unwrap();
        assert_eq!((p.value_reference, p.dimensions.clone()), (10, vec![1]));
        assert!(md
            .variable("p", "Float64", "input")
            .unwrap_err()
            .contains("output"));
        assert!(md
            .variable("q", "Float64", "input")
            .unwrap_err()
            .contains("no variable"));
    }

    #[test]
    fn refuses_fmi2_and_model_exchange_only() {
        let e = ModelDescription::parse(&XML.replace("3.0", "2.0"), "x.xml").unwrap_err();
        assert!(e.contains("FMI 3.0 FMUs only"), "{e}");
        let e = ModelDescription::parse(&XML.replace("CoSimulation", "ModelExchange"), "x.xml")
            .unwrap_err();
        assert!(e.contains("not a co-simulation FMU"), "{e}");
        let e = ModelDescription::parse("<a", "x.xml").unwrap_err();
        assert!(e.starts_with("x.xml:"), "{e}");
    }
}
