//! The whole front-to-back pipeline for one model, as the commands and library users
//! use it: parse, check (with table files), lower, assemble. Every stage's diagnostics
//! come back together with the source text, so the caller can render them.
//!
//! [`Compiled`] keeps what a model was compiled from (its text, AST, overrides and
//! tables) beside the checked model and the assembled system, so that a sweep compiles
//! it again at each value of a parameter from memory, never from its file:
//!
//! ```
//! use gear::pipeline::Compiled;
//! use gear::sweep::{run_sweep, SweepParam, SweepSpec};
//!
//! let text = "
//! param k = 3e8 N/m
//! material steel { E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }
//! node a { }
//! node b { }
//! gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  material = steel }
//! gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  material = steel }
//! mesh m { pinion = p  gear = w  stiffness = k  error = harmonic(amplitude = 5 um) }
//! model pair { dofs = torsional  reference = p  speed = 1000 rpm  reference_frame = relative }
//! ";
//! let model = Compiled::from_source("pair.gear", text, &gear::Options::default())
//!     .map_err(|f| format!("{:?}", f.diagnostics))?;
//! // Two values of the mesh stiffness `k`, each a short time response.
//! let spec = SweepSpec {
//!     param: SweepParam::Param("k".into()),
//!     from: 2e8,
//!     to: 4e8,
//!     steps: 2,
//!     cycles: 8,
//!     discard: 4,
//!     points_per_cycle: 32,
//!     ..SweepSpec::default()
//! };
//! let result = run_sweep(&model, &spec, None, &|_| {}).map_err(|e| e.to_string())?;
//! assert_eq!(result.runs[0].steps.len(), 2);
//! assert_eq!(result.header.unit, "N/m");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::assemble::{assemble, System};
use crate::check::{check_file, check_file_with, load_tables_beside, Options, Outcome, Override};
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::syntax::ast::File;
use crate::units::Dim;
use std::path::Path;

/// A model file taken as far as the pipeline goes.
pub struct Built {
    /// The source text, decoded.
    pub text: String,
    /// The checked model, when the check found no error.
    pub model: Option<Model>,
    /// The assembled system, when lowering and assembly succeeded too.
    pub system: Option<System>,
    /// Everything reported on the way (errors and warnings), sorted by position.
    pub diagnostics: Vec<Diagnostic>,
}

impl Built {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Check, lower and assemble a model file. `speed` overrides the reference speed
/// (rad/s) for the speed-dependent terms. I/O errors are returned as such.
pub fn build_path(path: &Path, opts: &Options, speed: Option<f64>) -> std::io::Result<Built> {
    let (text, bad_bytes) = crate::syntax::decode(std::fs::read(path)?);
    if let Some(d) = bad_bytes {
        return Ok(Built {
            text,
            model: None,
            system: None,
            diagnostics: vec![d],
        });
    }
    Ok(build_text(text, opts, Some(path), speed).1)
}

/// Parse, check (the table files beside `tables_beside`, when given), lower and
/// assemble `text`; its AST too when it parses.
fn build_text(
    text: String,
    opts: &Options,
    tables_beside: Option<&Path>,
    speed: Option<f64>,
) -> (Option<File>, Built) {
    let file = match crate::syntax::parse(&text) {
        Ok(f) => f,
        Err(d) => {
            let built = Built {
                text,
                model: None,
                system: None,
                diagnostics: vec![d],
            };
            return (None, built);
        }
    };
    let mut out = check_file(&file, opts);
    if let Some(path) = tables_beside {
        load_tables_beside(&mut out, path);
    }
    (Some(file), lower_and_assemble(text, out, speed))
}

/// Lower and assemble the model of a check's outcome.
fn lower_and_assemble(text: String, out: Outcome, speed: Option<f64>) -> Built {
    let mut diagnostics = out.diagnostics;
    let Some(model) = out.model else {
        return Built {
            text,
            model: None,
            system: None,
            diagnostics,
        };
    };
    let system = match crate::lower::lower(&model) {
        Err(d) => {
            diagnostics.extend(d);
            None
        }
        Ok(graph) => {
            diagnostics.extend(graph.warnings.iter().cloned());
            match assemble(&graph, speed) {
                Ok(s) => Some(s),
                Err(d) => {
                    diagnostics.extend(d);
                    None
                }
            }
        }
    };
    crate::diagnostics::sort(&mut diagnostics);
    Built {
        text,
        model: Some(model),
        system,
        diagnostics,
    }
}

/// A model compiled to its assembled system, with what it was compiled from: the
/// source text, its AST, the `--set` overrides (as written, and as the checker typed
/// them) and the table files it names (in `model.tables`). [`Compiled::with_overrides`]
/// compiles it again with other parameter values from these alone.
pub struct Compiled {
    /// The name diagnostics are shown under: the path as given, or the caller's name.
    pub name: String,
    /// The source text.
    pub text: String,
    /// Its syntax tree.
    pub(crate) file: File,
    /// The checked model, overrides applied.
    pub model: Model,
    /// The assembled system at the model's reference speed.
    pub system: System,
    /// The warnings of the check, lowering and assembly, sorted by position.
    pub warnings: Vec<Diagnostic>,
    written: Vec<(String, String)>,
    overrides: Vec<Override>,
}

/// A model that did not compile: its text and every diagnostic (errors and warnings),
/// sorted by position.
#[derive(Debug)]
pub struct Failed {
    /// The source text.
    pub text: String,
    /// Every diagnostic, sorted by position.
    pub diagnostics: Vec<Diagnostic>,
}

impl Compiled {
    /// Compile the model file at `path`, with the table files it names read beside it.
    /// I/O errors are returned as such, the model's errors as [`Failed`].
    pub fn from_path(path: &Path, opts: &Options) -> std::io::Result<Result<Compiled, Failed>> {
        let (text, bad_bytes) = crate::syntax::decode(std::fs::read(path)?);
        if let Some(d) = bad_bytes {
            return Ok(Err(Failed {
                text,
                diagnostics: vec![d],
            }));
        }
        let (file, built) = build_text(text, opts, Some(path), None);
        Ok(Compiled::from_built(
            path.display().to_string(),
            file,
            built,
            opts,
        ))
    }

    /// Compile model text held in memory, named `name` in diagnostics. No file is read:
    /// a model that names a table file does not lower.
    pub fn from_source(name: &str, text: &str, opts: &Options) -> Result<Compiled, Failed> {
        let (file, built) = build_text(text.to_string(), opts, None, None);
        Compiled::from_built(name.to_string(), file, built, opts)
    }

    fn from_built(
        name: String,
        file: Option<File>,
        built: Built,
        opts: &Options,
    ) -> Result<Compiled, Failed> {
        let has_errors = built.has_errors();
        match (file, built.model, built.system) {
            (Some(file), Some(model), Some(system)) if !has_errors => {
                // Each `--set` as the checker evaluated it, in the order written, so that
                // checking again applies them as the first check did.
                let overrides = opts
                    .overrides
                    .iter()
                    .filter_map(|(n, _)| {
                        let p = model.params.get(n).filter(|p| p.overridden)?;
                        Some(Override {
                            name: n.clone(),
                            value: p.value.clone(),
                        })
                    })
                    .collect();
                Ok(Compiled {
                    name,
                    text: built.text,
                    file,
                    model,
                    system,
                    warnings: built.diagnostics,
                    written: opts.overrides.clone(),
                    overrides,
                })
            }
            _ => Err(Failed {
                text: built.text,
                diagnostics: built.diagnostics,
            }),
        }
    }

    /// The `--set` overrides as written on the command line.
    pub fn written_overrides(&self) -> &[(String, String)] {
        &self.written
    }

    /// The `--set` overrides as the checker typed them (SI value and dimension).
    pub fn overrides(&self) -> &[Override] {
        &self.overrides
    }

    /// The dimension of the model's parameter `name`.
    pub fn param_dim(&self, name: &str) -> Option<Dim> {
        self.model.params.get(name).map(|p| p.value.dim)
    }

    /// What `gear snapshot` prints: a stable, reviewable text of the compiled system (DOF
    /// map, elements, meshes, derived values, loads, M/C/G/K summarised with content
    /// hashes, the lowest undamped frequencies), the same on every platform to the digits
    /// it prints. [`System::snapshot`] lists every matrix entry instead.
    ///
    /// ```
    /// let text = "
    /// node a { }
    /// node b { }
    /// gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
    /// gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
    /// mesh m { pinion = p  gear = w  stiffness = 3e8 N/m }
    /// model pair { dofs = torsional  reference = p  speed = 1000 rpm }
    /// ";
    /// let model = gear::pipeline::Compiled::from_source("pair.gear", text, &gear::Options::default())
    ///     .map_err(|f| format!("{:?}", f.diagnostics))?;
    /// let snap = model.snapshot();
    /// assert!(snap.starts_with("gear snapshot 1\n"));
    /// assert!(snap.contains("lowest undamped frequencies (1 rigid-body mode)"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn snapshot(&self) -> String {
        crate::snapshot::snapshot(&self.model, &self.system)
    }

    /// The model's canonical text (as `gear fmt` writes it), from the AST in memory.
    pub fn canonical_text(&self) -> String {
        crate::fmt::format_file(&self.file, &crate::syntax::unix_line_ends(&self.text))
    }

    /// The model checked again with `overrides` laid over the compiled ones (the last
    /// for a name wins), lowered and assembled: a sweep's step. Nothing is read: the
    /// AST and the tables are those in memory. The diagnostics when it fails.
    pub fn with_overrides(
        &self,
        overrides: &[Override],
    ) -> Result<(System, Model), Vec<Diagnostic>> {
        let typed: Vec<Override> = self
            .overrides
            .iter()
            .filter(|o| overrides.iter().all(|x| x.name != o.name))
            .chain(overrides)
            .cloned()
            .collect();
        let mut out = check_file_with(&self.file, &Options::default(), &typed);
        if let Some(model) = &mut out.model {
            model.tables = self.model.tables.clone();
        }
        let built = lower_and_assemble(String::new(), out, None);
        let has_errors = built.has_errors();
        match (built.model, built.system) {
            (Some(model), Some(mut system)) if !has_errors => {
                // A reduction the command line set (`--reduction`) holds for every value.
                system.graph.reduction = self.system.graph.reduction;
                Ok((system, model))
            }
            _ => Err(built.diagnostics),
        }
    }

    /// Run the time responses of this model in the coordinates of `reduction`
    /// (`--reduction`, over the model's `reduction` setting).
    pub(crate) fn set_reduction(&mut self, reduction: crate::reduction::Reduction) {
        self.system.graph.reduction = reduction;
        self.system.graph.reduction_span = None;
    }
}

impl Compiled {
    /// The model compiled again with `o` laid over the compiled overrides, as a whole
    /// `Compiled` (a map's row: a sweep of the model with one param set). Its written
    /// `--set` overrides are the original's.
    pub fn with_override(&self, o: Override) -> Result<Compiled, Vec<Diagnostic>> {
        let (system, model) = self.with_overrides(std::slice::from_ref(&o))?;
        let overrides = self
            .overrides
            .iter()
            .filter(|x| x.name != o.name)
            .cloned()
            .chain([o.clone()])
            .collect();
        Ok(Compiled {
            name: self.name.clone(),
            text: self.text.clone(),
            file: self.file.clone(),
            model,
            system,
            warnings: Vec::new(),
            written: self.written.clone(),
            overrides,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::T1;

    /// How a param sweep passed its value before it was typed: as `--set` text, in the
    /// SI unit of the param's dimension.
    fn old_override_text(si: f64, dim: Dim) -> String {
        let u = dim.si_unit();
        if u.is_empty() {
            format!("{si:e}")
        } else if let Some(den) = u.strip_prefix("1/") {
            format!("{si:e} / (1 {})", den.replace('/', "*"))
        } else {
            format!("{si:e} * (1 {u})")
        }
    }

    /// The typed value is the f64 the text form gave, to the bit: `{:e}` prints the
    /// shortest text that reads back as the same f64, and an SI unit's factor is 1.
    #[test]
    fn a_typed_override_is_the_value_the_text_form_gave() {
        let params = [
            ("p_plain", "2", Dim::NONE),
            ("p_length", "1 mm", Dim::LENGTH),
            ("p_rate", "2 / (1 s)", Dim::RATE),
            ("p_speed", "100 rpm", Dim::SPEED),
            ("p_stiffness", "1 N/m", Dim::STIFFNESS),
            ("p_torsional_damping", "1 N*m*s/rad", Dim::TORSIONAL_DAMPING),
            ("p_inertia", "1 kg*m^2", Dim::INERTIA),
            ("p_density", "7850 kg/m^3", Dim::DENSITY),
        ];
        let mut text = T1.to_string();
        for (name, value, _) in params {
            text.push_str(&format!("param {name} = {value}\n"));
        }
        let file = crate::syntax::parse(&text).unwrap();
        for (name, _, dim) in params {
            for v in [
                0.1 + 0.2,
                7.0 / 3.0,
                -3.3e-5,
                1e-7,
                123456.789e3,
                2.2e-298,
                1e300,
                0.0,
            ] {
                let written = Options {
                    overrides: vec![(name.to_string(), old_override_text(v, dim))],
                };
                let by_text = check_file(&file, &written);
                let by_value =
                    check_file_with(&file, &Options::default(), &[Override::si(name, v, dim)]);
                let si = |o: &Outcome| {
                    let m = o
                        .model
                        .as_ref()
                        .unwrap_or_else(|| panic!("{:?}", o.diagnostics));
                    m.params[name].value.si.to_bits()
                };
                assert_eq!(si(&by_text), v.to_bits(), "{name} = {v}");
                assert_eq!(si(&by_value), v.to_bits(), "{name} = {v}");
            }
        }
    }

    /// A parameter that depends on an overridden one takes the override, whatever the
    /// order of the overrides: `p_c = 2 p_b` is 6 mm with `p_b` set to 3 mm, also when
    /// `p_a`, whose declared value uses `p_c`, is set first (its dimension check
    /// evaluated `p_c` from the declared `p_b`, and `p_c` kept that 2 mm).
    #[test]
    fn a_param_follows_an_override_whatever_the_order() {
        let text = format!("{T1}param p_b = 1 mm\nparam p_c = 2 * p_b\nparam p_a = p_c + 1 mm\n");
        for set in [
            [("p_a", "5 mm"), ("p_b", "3 mm")],
            [("p_b", "3 mm"), ("p_a", "5 mm")],
        ] {
            let opts = Options {
                overrides: set
                    .iter()
                    .map(|(n, v)| (n.to_string(), v.to_string()))
                    .collect(),
            };
            let out = crate::check::check_source(&text, &opts);
            let m = out.model.unwrap_or_else(|| panic!("{:?}", out.diagnostics));
            let si = |n: &str| m.params[n].value.si;
            for (n, want) in [("p_a", 5e-3), ("p_b", 3e-3), ("p_c", 6e-3)] {
                assert!((si(n) - want).abs() < 1e-15, "{set:?}: {n} = {}", si(n));
            }
        }
    }

    /// Compiling again with no new override gives the compiled system, with the `--set`
    /// overrides still applied; a typed override gives what the same `--set` gives.
    #[test]
    fn compiling_again_keeps_the_set_overrides() {
        let set = |s: &[(&str, &str)]| Options {
            overrides: s
                .iter()
                .map(|(n, v)| (n.to_string(), v.to_string()))
                .collect(),
        };
        let at_6000 = Compiled::from_source("t1.gear", T1, &set(&[("speed", "6000 rpm")]))
            .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
        assert_eq!(at_6000.overrides().len(), 1);
        let (again, model) = at_6000.with_overrides(&[]).unwrap();
        assert_eq!(again.snapshot(), at_6000.system.snapshot());
        assert!(model.params["speed"].overridden);
        let w = 9000.0 * std::f64::consts::PI / 30.0;
        let (typed, _) = at_6000
            .with_overrides(&[Override::si("speed", w, Dim::SPEED)])
            .unwrap();
        let at_9000 = Compiled::from_source("t1.gear", T1, &set(&[("speed", "9000 rpm")]))
            .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
        assert_eq!(typed.snapshot(), at_9000.system.snapshot());
        assert_eq!(
            at_6000.written_overrides(),
            &[("speed".into(), "6000 rpm".into())]
        );
    }

    /// A typed override is checked as a written one: a parameter of the model, of its
    /// dimension, finite; each is error E0703.
    #[test]
    fn a_bad_typed_override_is_e0703() {
        let c = Compiled::from_source("t1.gear", T1, &Options::default())
            .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
        for (o, says) in [
            (
                Override::si("sped", 1.0, Dim::SPEED),
                "the model has no parameter `sped`",
            ),
            (
                Override::si("speed", 1.0, Dim::LENGTH),
                "is a length (m), but `speed` is",
            ),
            (
                Override::si("speed", f64::NAN, Dim::SPEED),
                "is not a finite number",
            ),
        ] {
            let d = c.with_overrides(&[o]).err().unwrap_or_default();
            assert_eq!(d.len(), 1, "{d:?}");
            assert_eq!(d[0].code, crate::diagnostics::codes::BAD_OVERRIDE);
            assert!(d[0].message.contains(says), "{}", d[0].message);
        }
    }
}
