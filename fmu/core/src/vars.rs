//! The variable table: value references, types, causalities and dimensions; the get/set
//! dispatch and `modelDescription.xml` are both generated from it.

use crate::Model;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Float64,
    UInt64,
    Boolean,
    String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Independent,
    StructuralParameter,
    Parameter,
    Input,
    Output,
}

/// Element count of a variable: a scalar, or an array sized by `n_edges` / `n_nodes`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    Scalar,
    Edges,
    Nodes,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub dim: Dim,
    pub unit: Option<&'static str>,
    pub description: &'static str,
}

/// A table entry (a `const fn`, so the models' tables stay `static`).
pub const fn var(
    name: &'static str,
    vr: u32,
    kind: Kind,
    causality: Causality,
    dim: Dim,
    unit: Option<&'static str>,
    description: &'static str,
) -> Var {
    Var {
        name,
        vr,
        kind,
        causality,
        dim,
        unit,
        description,
    }
}

pub const VR_TIME: u32 = 0;
pub const VR_N_EDGES: u32 = 1;
pub const VR_N_NODES: u32 = 2;
pub const VR_SCENE: u32 = 3;

/// The layer's own variables, common to every model.
pub const COMMON: &[Var] = &[
    Var {
        name: "time",
        vr: VR_TIME,
        kind: Kind::Float64,
        causality: Causality::Independent,
        dim: Dim::Scalar,
        unit: Some("s"),
        description: "Simulation time",
    },
    Var {
        name: "n_edges",
        vr: VR_N_EDGES,
        kind: Kind::UInt64,
        causality: Causality::StructuralParameter,
        dim: Dim::Scalar,
        unit: None,
        description: "Hydraulic edges of the scene's network (size of the edge arrays)",
    },
    Var {
        name: "n_nodes",
        vr: VR_N_NODES,
        kind: Kind::UInt64,
        causality: Causality::StructuralParameter,
        dim: Dim::Scalar,
        unit: None,
        description: "Hydraulic nodes of the scene's network (size of the node arrays)",
    },
    Var {
        name: "scene",
        vr: VR_SCENE,
        kind: Kind::String,
        causality: Causality::Parameter,
        dim: Dim::Scalar,
        unit: None,
        description: "Scene file (TOML); relative paths are resolved in the FMU's resources",
    },
];

/// Every variable of model `M`, ordered by value reference.
pub fn table<M: Model>() -> Vec<Var> {
    let mut v: Vec<Var> = COMMON.iter().chain(M::variables()).copied().collect();
    v.sort_by_key(|x| x.vr);
    v
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `modelDescription.xml` of model `M` with the structural parameters' and the scene's start
/// values.
pub fn model_description<M: Model>(n_edges: u64, n_nodes: u64, scene: &str) -> String {
    let mut x = String::new();
    x += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    x += &format!(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{id}\" instantiationToken=\"{tok}\" description=\"{d}\" generationTool=\"fdem {ver}\" variableNamingConvention=\"flat\">\n",
        id = M::ID,
        tok = M::TOKEN,
        d = esc(M::DESCRIPTION),
        ver = env!("CARGO_PKG_VERSION"),
    );
    x += &format!(
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\" providesIntermediateUpdate=\"false\"/>\n",
        M::ID
    );
    x += "  <UnitDefinitions>\n";
    for (unit, base) in [
        ("s", "s=\"1\""),
        ("m", "m=\"1\""),
        ("m2", "m=\"2\""),
        ("Pa", "kg=\"1\" m=\"-1\" s=\"-2\""),
        ("J", "kg=\"1\" m=\"2\" s=\"-2\""),
    ] {
        x += &format!("    <Unit name=\"{unit}\">\n      <BaseUnit {base}/>\n    </Unit>\n");
    }
    x += "  </UnitDefinitions>\n";
    x += "  <LogCategories>\n    <Category name=\"logStatusError\"/>\n    <Category name=\"logStatusWarning\"/>\n    <Category name=\"logInfo\"/>\n  </LogCategories>\n";
    x += "  <DefaultExperiment startTime=\"0\"/>\n";
    x += "  <ModelVariables>\n";
    let vars = table::<M>();
    for v in &vars {
        let (tag, extra) = match v.kind {
            Kind::Float64 => (
                "Float64",
                v.unit.map(|u| format!(" unit=\"{u}\"")).unwrap_or_default(),
            ),
            Kind::UInt64 => ("UInt64", String::new()),
            Kind::Boolean => ("Boolean", String::new()),
            Kind::String => ("String", String::new()),
        };
        let (causality, variability, initial) = match v.causality {
            Causality::Independent => ("independent", "continuous", None),
            Causality::StructuralParameter => ("structuralParameter", "fixed", Some("exact")),
            Causality::Parameter => ("parameter", "fixed", Some("exact")),
            Causality::Input => (
                "input",
                if v.kind == Kind::Float64 {
                    "continuous"
                } else {
                    "discrete"
                },
                None,
            ),
            Causality::Output => (
                "output",
                if v.kind == Kind::Float64 {
                    "continuous"
                } else {
                    "discrete"
                },
                Some("calculated"),
            ),
        };
        let start = match (v.vr, v.causality, v.kind, v.dim) {
            (VR_N_EDGES, ..) => Some(format!(" start=\"{n_edges}\"")),
            (VR_N_NODES, ..) => Some(format!(" start=\"{n_nodes}\"")),
            (_, Causality::Input, Kind::Float64, Dim::Scalar) => Some(" start=\"0\"".to_string()),
            (_, Causality::Input, Kind::Float64, _) => Some(" start=\"0\"".to_string()),
            (_, Causality::Input, Kind::Boolean, _) => Some(" start=\"false\"".to_string()),
            _ => None,
        };
        let initial = initial
            .map(|i| format!(" initial=\"{i}\""))
            .unwrap_or_default();
        let dims = match v.dim {
            Dim::Scalar => String::new(),
            Dim::Edges => format!("\n      <Dimension valueReference=\"{VR_N_EDGES}\"/>\n    "),
            Dim::Nodes => format!("\n      <Dimension valueReference=\"{VR_N_NODES}\"/>\n    "),
        };
        let head = format!(
            "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{initial}{extra}",
            v.name,
            v.vr,
            esc(v.description)
        );
        if v.kind == Kind::String {
            x += &format!(
                "{head}>\n      <Start value=\"{}\"/>\n    </{tag}>\n",
                esc(scene)
            );
        } else if dims.is_empty() {
            x += &format!("{head}{}/>\n", start.unwrap_or_default());
        } else {
            x += &format!("{head}{}>{dims}</{tag}>\n", start.unwrap_or_default());
        }
    }
    x += "  </ModelVariables>\n";
    x += "  <ModelStructure>\n";
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        x += &format!("    <Output valueReference=\"{}\"/>\n", v.vr);
    }
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        x += &format!("    <InitialUnknown valueReference=\"{}\"/>\n", v.vr);
    }
    x += "  </ModelStructure>\n";
    x += "</fmiModelDescription>\n";
    x
}
