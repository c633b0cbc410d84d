//! The analyses of a model as typed values: one options struct per analysis kind, with the
//! one `Default` of every setting, and the settings an `analysis` block or the command line
//! gives ([`Analysis`], one `*Settings` struct per kind, every field optional).
//!
//! How a setting gets its value: the command line's flag when it is given, else the
//! `analysis` block's property, else the options struct's `Default`. Each settings struct
//! reads its block once (`from_block`, through `AnalysisBlock`, which lowering
//! implements for the model's item in `lower::analysis`) into the same struct the command
//! line fills; [`SimulateSettings::over`] and the other `over`s lay one over the other,
//! and `resolve` applies the defaults. Nothing here knows the model or the text.
//!
//! One name per idea: the kept cycles are `--keep` / `keep` / `keep_cycles` (JSON), the
//! discarded ones `--discard` / `discard` / `discard` (JSON); `transient_cycles` and
//! `rms_cycles` are the blocks' deprecated names of `discard` and `keep`.

use serde::Serialize;
use std::f64::consts::PI;

/// rad/s to rpm, rounded as everywhere else (`w * 60 / (2 pi)`, not `w * (60 / (2 pi))`:
/// the two differ in the last bit and the outputs print every bit).
fn rpm(w: f64) -> f64 {
    w * 60.0 / (2.0 * PI)
}

/// A time integrator of `simulate` and `sweep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Newmark's average acceleration (implicit, unconditionally stable), with Newton
    /// iterations on the nonlinear forces.
    Newmark,
    /// Classical fourth-order Runge-Kutta with a fixed step.
    Rk4,
    /// Dormand-Prince 5(4) with an adaptive step and a relative tolerance.
    Rk45,
}

impl Integrator {
    /// The integrator's word (`newmark`, `rk4`, `rk45`), as flags, blocks and JSON write it.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Newmark => "newmark",
            Integrator::Rk4 => "rk4",
            Integrator::Rk45 => "rk45",
        }
    }
    /// The integrator named `word` (the one place the word is read).
    pub fn parse(word: &str) -> Option<Integrator> {
        [Integrator::Newmark, Integrator::Rk4, Integrator::Rk45]
            .into_iter()
            .find(|i| i.name() == word)
    }
}

/// Cycles discarded before the kept ones: a count, or enough for the slowest lightly
/// damped mode of the linearised system to decay to 1e-6 of its start (`auto`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discard {
    /// This many mesh cycles.
    Cycles(usize),
    /// As many as the slowest lightly damped mode needs to decay to 1e-6.
    Auto,
}

impl Discard {
    /// `--discard`'s text: a count of mesh cycles or `auto`.
    pub fn parse(s: &str) -> Result<Discard, String> {
        match s.trim() {
            "auto" => Ok(Discard::Auto),
            t => t
                .parse()
                .map(Discard::Cycles)
                .map_err(|_| format!("give a number of mesh cycles or `auto`, found `{s}`")),
        }
    }
}

/// Mesh cycles integrated when no setting gives them (nor a `discard` and `keep` pair).
pub const DEFAULT_CYCLES: usize = 200;

/// The cycle counts one layer of settings gives (the command line's flags, or an
/// `analysis` block's properties), each optional: `cycles` integrated, the last `keep`
/// kept for the statistics, `discard` dropped before them. Two of the three fix the
/// third (`discard + keep = cycles`; the checker's E0722 refuses a block whose three
/// contradict). [`CycleCounts::over`] lays the flags over a block and
/// [`CycleCounts::resolve`] turns the counts into the window a run integrates: the one
/// place where `gear simulate`, `gear sweep`, `gear map` and `gear run` get their cycle
/// counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleCounts {
    /// Cycles integrated.
    pub cycles: Option<usize>,
    /// Last cycles kept for the statistics.
    pub keep: Option<usize>,
    /// Cycles discarded before the kept ones (a count, or `auto`).
    pub discard: Option<Discard>,
}

/// The kept window when the settings give neither `keep` nor `discard`. The two
/// defaults are both contract (the flags' documentation and the golden outputs) and
/// agree at the default 200 cycles (50 kept); they part when `--cycles` is given. A
/// single time response keeps a fixed 50 cycles, so that its statistics and spectrum
/// cover the same window whatever it integrates (`--discard N` alone then runs N + 50
/// cycles); a sweep keeps a quarter of its cycles, so that `--cycles` alone scales the
/// cost of every step, transient and window together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeptByDefault {
    /// The last this many cycles.
    Last(usize),
    /// A quarter of the cycles (rounded down).
    Quarter,
}

impl KeptByDefault {
    /// `gear simulate` and `type = simulate` blocks: the last 50 cycles.
    pub const SIMULATE: KeptByDefault = KeptByDefault::Last(50);
    /// `gear sweep`, `gear map` and their blocks: a quarter of the cycles.
    pub const SWEEP: KeptByDefault = KeptByDefault::Quarter;
}

/// A run's cycles split into the discarded transient and the kept window, as
/// [`CycleCounts::resolve`] gives them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleWindow {
    /// Cycles integrated.
    pub cycles: usize,
    /// Cycles discarded before the kept ones; for `auto`, a placeholder that leaves
    /// `keep` kept (the run replaces it by the count the slowest mode needs).
    pub discard: usize,
    /// Last cycles kept for the statistics (may exceed `cycles` when given so: the
    /// range checks of `limits::check_time_options` report it).
    pub keep: usize,
    /// `discard = auto`.
    pub auto: bool,
}

impl CycleCounts {
    /// The cycles a layer gives by itself: `cycles`, or `discard + keep`.
    fn total(&self) -> Option<usize> {
        self.cycles.or(match (self.discard, self.keep) {
            (Some(Discard::Cycles(n)), Some(k)) => Some(n.saturating_add(k)),
            _ => None,
        })
    }

    /// `self` (the command line) over `below` (a block), as one layer: the total of the
    /// highest layer that gives one, and the kept window of the highest layer that gives
    /// `keep` or `discard` (with `discard = auto`, the kept count of either layer).
    pub fn over(self, below: CycleCounts) -> CycleCounts {
        let decides = if self.keep.is_some() || self.discard.is_some() {
            self
        } else {
            below
        };
        let auto_keep = (decides.discard == Some(Discard::Auto))
            .then(|| self.keep.or(below.keep))
            .flatten();
        CycleCounts {
            cycles: self.total().or(below.total()),
            keep: decides.keep.or(auto_keep),
            discard: decides.discard,
        }
    }

    /// The window to integrate, `kept` applied when neither `keep` nor `discard` is
    /// given. A discarded count wins over a kept one that contradicts it.
    pub fn resolve(self, kept: KeptByDefault) -> CycleWindow {
        let counted = match self.discard {
            Some(Discard::Cycles(n)) => Some(n),
            _ => None,
        };
        let cycles = self
            .total()
            .or(match kept {
                KeptByDefault::Last(m) => counted.map(|n| n.saturating_add(m)),
                KeptByDefault::Quarter => None,
            })
            .unwrap_or(DEFAULT_CYCLES);
        let default_keep = match kept {
            KeptByDefault::Last(m) => m,
            KeptByDefault::Quarter => cycles / 4,
        };
        let auto = self.discard == Some(Discard::Auto);
        let (discard, keep) = match (counted, self.keep) {
            _ if auto => {
                let keep = self.keep.unwrap_or(default_keep);
                (cycles.saturating_sub(keep.max(1)), keep)
            }
            (Some(n), _) => (n, cycles.saturating_sub(n)),
            (None, Some(k)) => (cycles.saturating_sub(k), k),
            (None, None) => (cycles.saturating_sub(default_keep), default_keep),
        };
        CycleWindow {
            cycles,
            discard,
            keep,
            auto,
        }
    }
}

impl CycleWindow {
    /// A discarded count that leaves no cycle to keep, in words (a usage error); zero
    /// cycles are `limits::check_time_options`'s to report.
    pub fn check(&self) -> Result<(), String> {
        if self.cycles >= 1 && self.discard >= self.cycles {
            return Err(format!(
                "--discard {} leaves no kept cycle of --cycles {}",
                self.discard, self.cycles
            ));
        }
        Ok(())
    }
}

/// What `simulate::simulate` integrates.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// Time integrator.
    pub integrator: Integrator,
    /// Mesh cycles integrated (of the first mesh).
    pub cycles: usize,
    /// Time steps per mesh cycle (the fixed step of newmark and rk4; rk45's first step).
    pub points_per_cycle: usize,
    /// Last cycles kept for the statistics and the records.
    pub keep_cycles: usize,
    /// Start at rest instead of the static equilibrium.
    pub from_rest: bool,
    /// Relative tolerance of rk45.
    pub tolerance: f64,
}

impl Default for SimulateOptions {
    fn default() -> Self {
        SimulateOptions {
            integrator: Integrator::Newmark,
            cycles: DEFAULT_CYCLES,
            points_per_cycle: 100,
            keep_cycles: match KeptByDefault::SIMULATE {
                KeptByDefault::Last(m) => m,
                KeptByDefault::Quarter => DEFAULT_CYCLES / 4,
            },
            from_rest: false,
            tolerance: 1e-6,
        }
    }
}

/// Options of the modal analysis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModesOptions {
    /// Number of flexible modes to report (all when `None`); rigid-body modes are always reported.
    pub count: Option<usize>,
    /// Undamped symmetric problem instead of the damped gyroscopic one.
    pub undamped: bool,
}

/// Options of the Campbell diagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampbellOptions {
    /// Start of the speed range (rpm).
    pub from_rpm: f64,
    /// End of the range; an analysis that does not give it runs to the model's speed.
    pub to_rpm: f64,
    /// Number of speeds (at least 2; both ends included).
    pub steps: usize,
    /// Number of tracked curves.
    pub count: usize,
    /// Mesh-frequency harmonics used as excitation orders.
    pub harmonics: usize,
    /// Worker threads (0: available parallelism, at most 2).
    pub threads: usize,
}

impl Default for CampbellOptions {
    fn default() -> Self {
        CampbellOptions {
            from_rpm: 0.0,
            to_rpm: 10000.0,
            steps: 51,
            count: 12,
            harmonics: 3,
            threads: 0,
        }
    }
}

/// What a sweep varies.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepParam {
    /// The reference speed (rad/s inside, rpm in the output).
    Speed,
    /// Mesh frequency over mesh natural frequency of the first mesh (module `sweep`).
    FrequencyRatio,
    /// A `param` of the model (SI value).
    Param(String),
}

impl SweepParam {
    /// The parameter named by `s`: `speed`, `frequency_ratio`, or the name of a `param`.
    pub fn parse(s: &str) -> SweepParam {
        match s {
            "speed" => SweepParam::Speed,
            "frequency_ratio" => SweepParam::FrequencyRatio,
            n => SweepParam::Param(n.to_string()),
        }
    }
    /// The parameter's name as written (`speed`, `frequency_ratio` or the param's name).
    pub fn name(&self) -> &str {
        match self {
            SweepParam::Speed => "speed",
            SweepParam::FrequencyRatio => "frequency_ratio",
            SweepParam::Param(n) => n,
        }
    }
}

/// Which way a sweep steps through its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From `from` to `to`.
    Up,
    /// From `to` to `from`.
    Down,
    /// Up, then down, each run continuing from the end state of its previous step.
    Both,
}

impl Direction {
    /// The direction named `up`, `down` or `both`; `None` for any other word.
    pub fn parse(s: &str) -> Option<Direction> {
        match s {
            "up" => Some(Direction::Up),
            "down" => Some(Direction::Down),
            "both" => Some(Direction::Both),
            _ => None,
        }
    }
}

/// Settings of a sweep. `from` and `to` are SI (rad/s for speed, the parameter's SI
/// unit for a param, plain for frequency_ratio); `steps` values, both ends included.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// What is swept.
    pub param: SweepParam,
    /// First value (SI).
    pub from: f64,
    /// Last value (SI).
    pub to: f64,
    /// Number of values, both ends included.
    pub steps: usize,
    /// Up, down or both.
    pub direction: Direction,
    /// Mesh cycles integrated per step.
    pub cycles: usize,
    /// Cycles discarded as transient; the rest are kept.
    pub discard: usize,
    /// `--discard auto`: `run_sweep` replaces `discard` by the cycles the slowest
    /// lightly damped mode needs to decay to 1e-6 over the sweep's values
    /// (`simulate::auto_discard`) and `cycles` by that plus the kept `cycles - discard`.
    pub auto_discard: bool,
    /// Time steps per mesh cycle.
    pub points_per_cycle: usize,
    /// Time integrator.
    pub integrator: Integrator,
    /// Each step starts from the end state of the previous one (continuation); otherwise
    /// from the static equilibrium.
    pub continuation: bool,
    /// Relative tolerance of rk45.
    pub tolerance: f64,
    /// Parameter values (in output units: rpm for speed) whose records are kept for
    /// detail plots; the nearest step of each run.
    pub detail: Vec<f64>,
    /// Dominant spectral lines per step and mesh.
    pub spectrum: bool,
    /// Largest Lyapunov exponent per step (`sweep::lyapunov`), used in the motion class.
    pub lyapunov: bool,
    /// Dimensionless DTE (module `sweep`): divided by the half backlash `b` of the only
    /// mesh (its rate by `b omega_n`), keys without the unit.
    pub dimensionless: bool,
    /// The Floquet multipliers of the orbit every step settled on
    /// (`continuation::settled`).
    pub floquet: bool,
}

impl Default for SweepSpec {
    fn default() -> Self {
        let time = SimulateOptions::default();
        SweepSpec {
            param: SweepParam::Speed,
            from: 0.0,
            to: 0.0,
            steps: 51,
            direction: Direction::Up,
            cycles: time.cycles,
            discard: CycleCounts::default().resolve(KeptByDefault::SWEEP).discard,
            auto_discard: false,
            points_per_cycle: time.points_per_cycle,
            integrator: time.integrator,
            continuation: true,
            tolerance: time.tolerance,
            detail: Vec::new(),
            spectrum: false,
            lyapunov: false,
            dimensionless: false,
            floquet: false,
        }
    }
}

impl SweepSpec {
    /// A parameter value (SI) in output units: rpm for speed, SI otherwise.
    pub fn output_value(&self, si: f64) -> f64 {
        match self.param {
            SweepParam::Speed => rpm(si),
            _ => si,
        }
    }

    /// A warning for every `--detail` value outside the swept range (its nearest
    /// step, an end of the range, is plotted instead), written in the unit the sweep
    /// shows: `shown` is `(per_value, symbol)`, how many of the shown unit one output
    /// value is and the unit's symbol (`(1000, "mm")` for a backlash in m shown in mm),
    /// or `None` for the output unit itself (rpm for speed, SI for a param: `si_unit`).
    pub fn detail_warnings(&self, shown: Option<(f64, &str)>, si_unit: &str) -> Vec<String> {
        let (a, b) = (self.output_value(self.from), self.output_value(self.to));
        let (lo, hi) = (a.min(b), a.max(b));
        // Half a step of slack: a value written with fewer digits than an end is in.
        let slack = (hi - lo) / (2.0 * self.steps.max(2) as f64 - 2.0);
        let (scale, symbol) = match (shown, &self.param) {
            (Some((per_value, symbol)), _) => (per_value, symbol),
            (None, SweepParam::Speed) => (1.0, "rpm"),
            (None, _) => (1.0, si_unit),
        };
        let unit = if symbol.is_empty() {
            String::new()
        } else {
            format!(" {symbol}")
        };
        let number = |x: f64| crate::render::number(x * scale);
        self.detail
            .iter()
            .filter(|&&x| !(x >= lo - slack && x <= hi + slack))
            .map(|&x| {
                let nearest = if (x - lo).abs() <= (x - hi).abs() { lo } else { hi };
                format!(
                    "--detail {}{unit} is outside the swept range {} to {}{unit}; the step at {}{unit} is plotted",
                    number(x),
                    number(lo),
                    number(hi),
                    number(nearest)
                )
            })
            .collect()
    }
}

/// A probe name as written, with where it was written (a block's string; `None` on the
/// command line).
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeName {
    /// The probe as written: a node, `node.dof`, a bearing or a mesh.
    pub name: String,
    /// Where the block wrote it (`None` for a command-line probe).
    pub span: Option<crate::syntax::ast::Span>,
}

impl ProbeName {
    /// A name from the command line.
    pub fn flag(name: &str) -> ProbeName {
        ProbeName {
            name: name.to_string(),
            span: None,
        }
    }
}

/// One `analysis` block: its name and what it computes.
#[derive(Debug, Clone)]
pub struct NamedAnalysis {
    /// The block's name.
    pub name: String,
    /// Its kind and settings.
    pub analysis: Analysis,
}

/// An analysis and the settings its block gives (every kind the schema has,
/// `schema::ANALYSIS_TYPES`).
#[derive(Debug, Clone)]
pub enum Analysis {
    /// `type = static`: the static equilibrium under the loads.
    Static(StaticSettings),
    /// `type = modes`: natural frequencies and mode shapes.
    Modes(ModesSettings),
    /// `type = campbell`: frequencies over a speed range, critical speeds.
    Campbell(CampbellSettings),
    /// `type = simulate`: a nonlinear time response at one speed.
    Simulate(SimulateSettings),
    /// `type = sweep`: time responses over a range of a parameter.
    Sweep(SweepSettings),
    /// `type = map`: a sweep for each value of a second parameter.
    Map(MapSettings),
    /// `type = response`: the linear steady-state response to the transmission errors.
    Response(ResponseSettings),
    /// `type = fit`: model updating by the model's `fit` block (`gear fit`).
    Fit(FitSettings),
    /// `type = continue`: periodic orbits followed over a parameter (`gear continue`).
    Continue(ContinueSettings),
}

impl Analysis {
    /// The kind's word, as the block's `type` writes it.
    pub fn kind(&self) -> &'static str {
        match self {
            Analysis::Static(_) => "static",
            Analysis::Modes(_) => "modes",
            Analysis::Campbell(_) => "campbell",
            Analysis::Simulate(_) => "simulate",
            Analysis::Sweep(_) => "sweep",
            Analysis::Map(_) => "map",
            Analysis::Response(_) => "response",
            Analysis::Fit(_) => "fit",
            Analysis::Continue(_) => "continue",
        }
    }

    /// The analysis a block describes: its `type` word picks the kind, whose settings
    /// read the rest (`None` for a block of no known type, which the checker refuses).
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> Option<Analysis> {
        Some(match block.word("type")? {
            "static" => Analysis::Static(StaticSettings::from_block(block)),
            "modes" => Analysis::Modes(ModesSettings::from_block(block)),
            "campbell" => Analysis::Campbell(CampbellSettings::from_block(block)),
            "simulate" => Analysis::Simulate(SimulateSettings::from_block(block)),
            "sweep" => Analysis::Sweep(SweepSettings::from_block(block)),
            "map" => Analysis::Map(MapSettings::from_block(block)),
            "response" => Analysis::Response(ResponseSettings::from_block(block)),
            "fit" => Analysis::Fit(FitSettings::from_block(block)),
            "continue" => Analysis::Continue(ContinueSettings::from_block(block)),
            _ => return None,
        })
    }
}

/// An `analysis` block as the settings read it: its checked properties by name (lowering
/// adapts the model's item to it, `lower::analysis`, so that this module needs neither
/// the model nor the text). A property the block does not write is `None`.
pub(crate) trait AnalysisBlock {
    /// The property's number in SI units (an integer as a number too).
    fn number(&self, prop: &str) -> Option<f64>;
    /// The property's word (`rk4`, `auto`, `on`, a param's name).
    fn word(&self, prop: &str) -> Option<&str>;

    /// A count: the property's number, truncated, a negative one as 0.
    fn count(&self, prop: &str) -> Option<usize> {
        self.number(prop).map(|v| v.max(0.0) as usize)
    }
    /// A switch: on when the block writes `on` or `true`.
    fn switch(&self, prop: &str) -> bool {
        matches!(self.word(prop), Some("on" | "true"))
    }
    /// The `integrator` property.
    fn integrator(&self) -> Option<Integrator> {
        self.word("integrator").and_then(Integrator::parse)
    }
    /// The `probes` property: the names in its list of strings, with their spans.
    fn probes(&self) -> Vec<ProbeName> {
        Vec::new()
    }
    /// The `discard` property: `auto` or a count of cycles.
    fn discard(&self) -> Option<Discard> {
        match self.word("discard") {
            Some("auto") => Some(Discard::Auto),
            _ => self.count("discard").map(Discard::Cycles),
        }
    }
}

/// Model updating (`type = fit`, `gear fit`): which `fit` block to run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FitSettings {
    /// The `fit` block's name (the model's first when `None`).
    pub block: Option<String>,
}

impl FitSettings {
    /// The settings a `fit` analysis block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> FitSettings {
        FitSettings {
            block: block.word("fit").map(str::to_string),
        }
    }
    /// `self` (the command line) over `below` (the block).
    pub fn over(self, below: &FitSettings) -> FitSettings {
        FitSettings {
            block: self.block.or_else(|| below.block.clone()),
        }
    }
}

/// The static analysis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StaticSettings {
    /// Reference speed (rad/s; the model's when `None`).
    pub speed: Option<f64>,
}

impl StaticSettings {
    /// The settings a `static` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> StaticSettings {
        StaticSettings {
            speed: block.number("speed"),
        }
    }
    /// `self` (the command line) over `below` (the block).
    pub fn over(self, below: &StaticSettings) -> StaticSettings {
        StaticSettings {
            speed: self.speed.or(below.speed),
        }
    }
}

/// The modal analysis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ModesSettings {
    /// Reference speed (rad/s; the model's when `None`).
    pub speed: Option<f64>,
    /// Modes kept, lowest first (all when `None`).
    pub count: Option<usize>,
    /// A switch: it can only ask for the undamped problem.
    pub undamped: bool,
    /// Each mode's shape per DOF in the JSON (`--shapes`, `shapes = on`).
    pub shapes: bool,
}

impl ModesSettings {
    /// The settings a `modes` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> ModesSettings {
        ModesSettings {
            speed: block.number("speed"),
            count: block.count("count"),
            undamped: block.switch("undamped"),
            shapes: block.switch("shapes"),
        }
    }
    /// `self` (the command line) over `below` (the block).
    pub fn over(self, below: &ModesSettings) -> ModesSettings {
        ModesSettings {
            speed: self.speed.or(below.speed),
            count: self.count.or(below.count),
            undamped: self.undamped || below.undamped,
            shapes: self.shapes || below.shapes,
        }
    }
    /// The speed and the options of the modal analysis.
    pub fn resolve(&self) -> (Option<f64>, ModesOptions) {
        (
            self.speed,
            ModesOptions {
                count: self.count,
                undamped: self.undamped,
            },
        )
    }
}

/// The Campbell diagram.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CampbellSettings {
    /// Range of the reference speed (rad/s).
    pub from: Option<f64>,
    /// End of the speed range (rad/s).
    pub to: Option<f64>,
    /// Number of speeds, both ends included.
    pub steps: Option<usize>,
    /// Modes followed over the range.
    pub count: Option<usize>,
    /// Mesh-frequency harmonics drawn as excitation orders.
    pub harmonics: Option<usize>,
}

impl CampbellSettings {
    /// The settings a `campbell` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> CampbellSettings {
        CampbellSettings {
            from: block.number("from"),
            to: block.number("to"),
            steps: block.count("steps"),
            count: block.count("count"),
            harmonics: block.count("harmonics"),
        }
    }
    /// `self` (the command line) over `below` (the block).
    pub fn over(self, below: &CampbellSettings) -> CampbellSettings {
        CampbellSettings {
            from: self.from.or(below.from),
            to: self.to.or(below.to),
            steps: self.steps.or(below.steps),
            count: self.count.or(below.count),
            harmonics: self.harmonics.or(below.harmonics),
        }
    }
    /// The options (the range ends, when not given, at `reference_speed`, rad/s), or the
    /// setting out of its range in words.
    pub fn resolve(&self, reference_speed: f64) -> Result<CampbellOptions, String> {
        let d = CampbellOptions::default();
        let o = CampbellOptions {
            from_rpm: self.from.map_or(d.from_rpm, rpm),
            to_rpm: rpm(self.to.unwrap_or(reference_speed)),
            steps: self.steps.unwrap_or(d.steps),
            count: self.count.unwrap_or(d.count),
            harmonics: self.harmonics.unwrap_or(d.harmonics),
            threads: d.threads,
        };
        if o.steps < 2 {
            return Err("--steps must be at least 2 (both ends are included)".into());
        }
        if o.count == 0 {
            return Err("--count 0: give the number of tracked frequencies, at least 1".into());
        }
        if !(1..=crate::limits::MAX_HARMONICS).contains(&o.harmonics) {
            return Err(format!(
                "--harmonics {}: give 1 to {} mesh-frequency harmonics",
                o.harmonics,
                crate::limits::MAX_HARMONICS
            ));
        }
        Ok(o)
    }
}

/// The time response.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulateSettings {
    /// Reference speed (rad/s; the model's when `None`).
    pub speed: Option<f64>,
    /// Time integrator.
    pub integrator: Option<Integrator>,
    /// Mesh cycles integrated.
    pub cycles: Option<usize>,
    /// Last cycles kept for the statistics.
    pub keep: Option<usize>,
    /// Cycles discarded before the kept ones: without `cycles`, `cycles` is `discard +
    /// keep`; with it, `keep` is `cycles - discard`.
    pub discard: Option<Discard>,
    /// Time steps per mesh cycle.
    pub points_per_cycle: Option<usize>,
    /// Relative tolerance of rk45.
    pub tolerance: Option<f64>,
    /// Start at rest instead of the static equilibrium.
    pub from_rest: bool,
    /// Single-mesh models: time in 1/omega_n, DTE in half backlashes.
    pub dimensionless: bool,
    /// Probed quantities (`--probe`, `probes`): the command line's replace the block's.
    pub probes: Vec<ProbeName>,
    /// The periodic orbit the run settled on and its Floquet multipliers (`--floquet`).
    pub floquet: bool,
}

/// A time response to run: the speed (rad/s, the model's when `None`), what to integrate,
/// and what is decided at the speed.
#[derive(Debug, Clone)]
pub struct SimulateAnalysis {
    /// Reference speed (rad/s); the model's when `None`.
    pub speed: Option<f64>,
    /// What to integrate.
    pub options: SimulateOptions,
    /// `--discard auto`: the discarded cycles follow the slowest mode (the kept stay).
    pub auto_discard: bool,
    /// Single-mesh models: time in 1/omega_n, DTE in half backlashes.
    pub dimensionless: bool,
    /// Quantities recorded by name.
    pub probes: Vec<ProbeName>,
    /// Converge the orbit the run settled on and report its multipliers.
    pub floquet: bool,
}

impl SimulateSettings {
    /// The settings a `simulate` block writes. A block's discarded cycles come out of
    /// its `cycles`, 200 when not written (the checker's E0722 counts them so).
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> SimulateSettings {
        let (cycles, keep, discard) = (block.count("cycles"), block.count("keep"), block.discard());
        let cycles = match discard {
            Some(Discard::Cycles(_)) if cycles.is_none() && keep.is_none() => Some(DEFAULT_CYCLES),
            _ => cycles,
        };
        SimulateSettings {
            speed: block.number("speed"),
            integrator: block.integrator(),
            cycles,
            keep,
            discard,
            points_per_cycle: block.count("points_per_cycle"),
            tolerance: block.number("tolerance"),
            from_rest: false,
            dimensionless: false,
            probes: block.probes(),
            floquet: block.switch("floquet"),
        }
    }
    /// `self` (the command line) over `below` (the block).
    pub fn over(self, below: &SimulateSettings) -> SimulateSettings {
        let counts = self.cycle_counts().over(below.cycle_counts());
        SimulateSettings {
            speed: self.speed.or(below.speed),
            integrator: self.integrator.or(below.integrator),
            cycles: counts.cycles,
            keep: counts.keep,
            discard: counts.discard,
            points_per_cycle: self.points_per_cycle.or(below.points_per_cycle),
            tolerance: self.tolerance.or(below.tolerance),
            from_rest: self.from_rest || below.from_rest,
            dimensionless: self.dimensionless || below.dimensionless,
            probes: if self.probes.is_empty() {
                below.probes.clone()
            } else {
                self.probes
            },
            floquet: self.floquet || below.floquet,
        }
    }
    /// The run, defaults applied, or the setting out of its range in words.
    pub fn resolve(&self) -> Result<SimulateAnalysis, String> {
        let d = SimulateOptions::default();
        let window = self.cycle_counts().resolve(KeptByDefault::SIMULATE);
        let options = SimulateOptions {
            integrator: self.integrator.unwrap_or(d.integrator),
            cycles: window.cycles,
            points_per_cycle: self.points_per_cycle.unwrap_or(d.points_per_cycle),
            keep_cycles: window.keep,
            from_rest: self.from_rest,
            tolerance: self.tolerance.unwrap_or(d.tolerance),
        };
        crate::limits::check_time_options(
            options.cycles,
            options.points_per_cycle,
            Some(options.keep_cycles),
            options.tolerance,
        )?;
        window.check()?;
        Ok(SimulateAnalysis {
            speed: self.speed,
            options,
            auto_discard: window.auto,
            dimensionless: self.dimensionless,
            probes: self.probes.clone(),
            floquet: self.floquet,
        })
    }
    /// The cycle counts these settings give.
    pub fn cycle_counts(&self) -> CycleCounts {
        CycleCounts {
            cycles: self.cycles,
            keep: self.keep,
            discard: self.discard,
        }
    }
}

/// The steady-state frequency response: one speed, or a range of speeds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResponseSettings {
    /// One reference speed (rad/s).
    pub speed: Option<f64>,
    /// A range of reference speeds (rad/s), both ends included.
    pub from: Option<f64>,
    /// End of the speed range (rad/s).
    pub to: Option<f64>,
    /// Number of speeds, both ends included.
    pub steps: Option<usize>,
    /// Transmission-error harmonics per mesh.
    pub harmonics: Option<usize>,
    /// Quantities reported by name.
    pub probes: Vec<ProbeName>,
}

/// The most speeds one `response` solves (each a handful of sparse factorisations).
pub const RESPONSE_MAX_SPEEDS: usize = 100_000;

/// The default number of transmission-error harmonics of `response`.
pub const RESPONSE_HARMONICS: usize = 3;

impl ResponseSettings {
    /// The settings a `response` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> ResponseSettings {
        ResponseSettings {
            speed: block.number("speed"),
            from: block.number("from"),
            to: block.number("to"),
            steps: block.count("steps"),
            harmonics: block.count("harmonics"),
            probes: block.probes(),
        }
    }
    /// `self` (the command line) over `below` (the block): a speed or a range on the
    /// command line replaces the block's speeds.
    pub fn over(self, below: &ResponseSettings) -> ResponseSettings {
        let own_speeds = self.speed.is_some() || self.from.is_some() || self.to.is_some();
        let speeds = if own_speeds { &self } else { below };
        ResponseSettings {
            speed: speeds.speed,
            from: speeds.from,
            to: speeds.to,
            steps: self.steps.or(below.steps),
            harmonics: self.harmonics.or(below.harmonics),
            probes: if self.probes.is_empty() {
                below.probes.clone()
            } else {
                self.probes.clone()
            },
        }
    }
    /// The reference speeds (rad/s): the one speed, the range, or `model_speed`; the
    /// setting out of its range in words.
    pub fn speeds(&self, model_speed: f64) -> Result<Vec<f64>, String> {
        match (self.speed, self.from, self.to) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err("give either --speed or --from/--to, not both".into())
            }
            (Some(s), None, None) => Ok(vec![s]),
            (None, Some(a), Some(b)) => {
                let n = self.steps.unwrap_or(51);
                if !(2..=RESPONSE_MAX_SPEEDS).contains(&n) {
                    return Err(format!(
                        "--steps {n}: give 2 to {} speeds",
                        RESPONSE_MAX_SPEEDS
                    ));
                }
                Ok((0..n)
                    .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                    .collect())
            }
            (None, Some(_), None) | (None, None, Some(_)) => {
                Err("a speed range needs both --from and --to".into())
            }
            (None, None, None) => Ok(vec![model_speed]),
        }
    }
    /// The transmission-error harmonics, in range.
    pub fn harmonics(&self) -> Result<usize, String> {
        let h = self.harmonics.unwrap_or(RESPONSE_HARMONICS);
        if !(1..=crate::limits::MAX_HARMONICS).contains(&h) {
            return Err(format!(
                "--harmonics {h}: give 1 to {} harmonics",
                crate::limits::MAX_HARMONICS
            ));
        }
        Ok(h)
    }
}

/// A sweep. `from` and `to` are SI in the swept parameter's unit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepSettings {
    /// What is swept (`speed` when `None`).
    pub param: Option<SweepParam>,
    /// First value (SI).
    pub from: Option<f64>,
    /// Last value (SI).
    pub to: Option<f64>,
    /// Number of values, both ends included.
    pub steps: Option<usize>,
    /// Up, down or both.
    pub direction: Option<Direction>,
    /// Mesh cycles integrated per step.
    pub cycles: Option<usize>,
    /// Cycles kept for the statistics (the rest are discarded).
    pub keep: Option<usize>,
    /// Cycles discarded before the kept ones.
    pub discard: Option<Discard>,
    /// Time steps per mesh cycle.
    pub points_per_cycle: Option<usize>,
    /// Time integrator.
    pub integrator: Option<Integrator>,
    /// Relative tolerance of rk45.
    pub tolerance: Option<f64>,
    /// Every step starts from the static equilibrium, not from the previous step's end.
    pub no_continuation: bool,
    /// Dominant spectral lines per step and mesh.
    pub spectrum: bool,
    /// Values (output units: rpm for speed) whose records are kept for detail figures.
    pub detail: Vec<f64>,
    /// Largest Lyapunov exponent per step.
    pub lyapunov: bool,
    /// Single-mesh models: DTE in half backlashes, time in 1/omega_n.
    pub dimensionless: bool,
    /// The Floquet multipliers of the orbit every step settled on (`--floquet`).
    pub floquet: bool,
}

impl SweepSettings {
    /// The settings a `sweep` block writes (the reference speed when it names no `param`).
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> SweepSettings {
        SweepSettings {
            param: Some(SweepParam::parse(block.word("param").unwrap_or("speed"))),
            from: block.number("from"),
            to: block.number("to"),
            steps: block.count("steps"),
            direction: block.word("direction").and_then(Direction::parse),
            cycles: block.count("cycles"),
            keep: block.count("keep"),
            discard: block.discard(),
            points_per_cycle: block.count("points_per_cycle"),
            integrator: block.integrator(),
            tolerance: block.number("tolerance"),
            lyapunov: block.switch("lyapunov"),
            dimensionless: block.switch("dimensionless"),
            floquet: block.switch("floquet"),
            ..SweepSettings::default()
        }
    }
    /// The cycle counts these settings give.
    pub fn cycle_counts(&self) -> CycleCounts {
        CycleCounts {
            cycles: self.cycles,
            keep: self.keep,
            discard: self.discard,
        }
    }
    /// The parameter swept: the given one, else the reference speed.
    pub fn param_or_speed(&self) -> SweepParam {
        self.param.clone().unwrap_or(SweepParam::Speed)
    }
}

/// A map: one sweep (`sweep`: its settings, as a `sweep` block writes them) for each
/// value of the param `over` from `over_from` to `over_to` (SI) in `over_steps` values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapSettings {
    /// The sweep run along each row.
    pub sweep: SweepSettings,
    /// The param the rows vary.
    pub over: Option<String>,
    /// First value of `over` (SI).
    pub over_from: Option<f64>,
    /// Last value of `over` (SI).
    pub over_to: Option<f64>,
    /// Number of rows, both ends included.
    pub over_steps: Option<usize>,
}

impl MapSettings {
    /// The settings a `map` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> MapSettings {
        MapSettings {
            sweep: SweepSettings::from_block(block),
            over: block.word("over").map(str::to_string),
            over_from: block.number("over_from"),
            over_to: block.number("over_to"),
            over_steps: block.count("over_steps"),
        }
    }
}

/// The continuation of periodic orbits (`gear continue`, `type = continue` blocks):
/// what to follow and how. `from`, `to` and `start` are SI in the parameter's unit (rad/s
/// for the speed).
#[derive(Debug, Clone)]
pub struct ContinueSpec {
    /// The parameter followed.
    pub param: SweepParam,
    /// Start of the range in SI (rad/s for speed).
    pub from: f64,
    /// End of the range in SI (rad/s for speed).
    pub to: f64,
    /// Where the first orbit is sought, when not at `from` (SI).
    pub start: Option<f64>,
    /// Mesh periods per orbit (a period-N branch).
    pub period: usize,
    /// Most points on the branch before the continuation stops.
    pub max_points: usize,
    /// The integrator the orbits are shot with (Newmark or RK4).
    pub integrator: Integrator,
    /// Time steps per mesh period.
    pub points_per_cycle: usize,
    /// Periods integrated from the static equilibrium before the first Newton solve.
    pub settle: usize,
    /// Report in the dimensionless units of the single-DOF oscillator.
    pub dimensionless: bool,
    /// Probed quantities (`--probe`, `probes`): RMS and largest magnitude per point.
    pub probes: Vec<ProbeName>,
    /// Levels of branch switching at period doublings (`--switch`, `--switch-depth`):
    /// 0 follows the one branch, 1 also the period-2N branches it sheds, 2 theirs too.
    pub switch_depth: usize,
}

impl Default for ContinueSpec {
    fn default() -> Self {
        ContinueSpec {
            param: SweepParam::Speed,
            from: 0.0,
            to: 0.0,
            start: None,
            period: 1,
            max_points: 200,
            integrator: Integrator::Rk4,
            points_per_cycle: 100,
            settle: 100,
            dimensionless: false,
            probes: Vec::new(),
            switch_depth: 0,
        }
    }
}

/// The settings of a continuation that a `continue` block or the command line gives.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContinueSettings {
    /// The parameter followed (the reference speed when a block names none).
    pub param: Option<SweepParam>,
    /// Start of the range (SI, in the parameter's unit).
    pub from: Option<f64>,
    /// End of the range (SI).
    pub to: Option<f64>,
    /// Where the first orbit is sought (SI).
    pub start: Option<f64>,
    /// Mesh periods per orbit.
    pub period: Option<usize>,
    /// Most points on the branch.
    pub max_points: Option<usize>,
    /// The integrator the orbits are shot with.
    pub integrator: Option<Integrator>,
    /// Time steps per mesh period.
    pub points_per_cycle: Option<usize>,
    /// Report in the dimensionless units of the single-DOF oscillator.
    pub dimensionless: bool,
    /// The command line's probes replace the block's.
    pub probes: Vec<ProbeName>,
    /// Switch onto the period-2N branch at every period doubling (`--switch`, `switch`).
    pub switch: bool,
    /// Levels of switching (`--switch-depth`, `switch_depth`; default 1 with `switch`).
    pub switch_depth: Option<usize>,
}

/// Most mesh periods per orbit of a continuation (`--period`, `period`).
pub const CONTINUE_MAX_PERIOD: usize = 64;

/// Most levels of branch switching at period doublings (`--switch-depth`): a period-1
/// branch, its period-2, 4, 8, 16, 32 and 64 branches.
pub const CONTINUE_MAX_SWITCH_DEPTH: usize = 6;

impl ContinueSettings {
    /// The settings a `continue` block writes.
    pub(crate) fn from_block(block: &dyn AnalysisBlock) -> ContinueSettings {
        ContinueSettings {
            param: Some(SweepParam::parse(block.word("param").unwrap_or("speed"))),
            from: block.number("from"),
            to: block.number("to"),
            start: block.number("start"),
            period: block.count("period"),
            max_points: block.count("max_points"),
            integrator: block.integrator(),
            points_per_cycle: block.count("points_per_cycle"),
            dimensionless: block.switch("dimensionless"),
            probes: block.probes(),
            switch: block.switch("switch"),
            switch_depth: block.count("switch_depth"),
        }
    }
    /// `self` (the command line) over `below` (the block). A parameter on the command
    /// line other than the block's replaces the block's range too (its values are in
    /// another unit).
    pub fn over(self, below: &ContinueSettings) -> ContinueSettings {
        let same = self.param.is_none() || self.param == below.param;
        let range =
            |mine: Option<f64>, theirs: Option<f64>| mine.or(if same { theirs } else { None });
        ContinueSettings {
            param: self.param.clone().or(below.param.clone()),
            from: range(self.from, below.from),
            to: range(self.to, below.to),
            start: range(self.start, below.start),
            period: self.period.or(below.period),
            max_points: self.max_points.or(below.max_points),
            integrator: self.integrator.or(below.integrator),
            points_per_cycle: self.points_per_cycle.or(below.points_per_cycle),
            dimensionless: self.dimensionless || below.dimensionless,
            probes: if self.probes.is_empty() {
                below.probes.clone()
            } else {
                self.probes
            },
            switch: self.switch || below.switch,
            switch_depth: self.switch_depth.or(below.switch_depth),
        }
    }
    /// The continuation, defaults applied, or the setting out of its range in words.
    pub fn resolve(&self) -> Result<ContinueSpec, String> {
        let d = ContinueSpec::default();
        let param = self
            .param
            .clone()
            .ok_or("give --param (speed, frequency_ratio or a param's name)")?;
        let from = self.from.ok_or("give --from (the start of the range)")?;
        let to = self.to.ok_or("give --to (the end of the range)")?;
        if !(from.is_finite() && to.is_finite()) || from == to {
            return Err("--from and --to must be two different finite values".into());
        }
        if let Some(s) = self.start {
            if !(s >= from.min(to) && s <= from.max(to)) {
                return Err("--start must lie between --from and --to".into());
            }
        }
        let spec = ContinueSpec {
            param,
            from,
            to,
            start: self.start,
            period: self.period.unwrap_or(d.period),
            max_points: self.max_points.unwrap_or(d.max_points),
            integrator: self.integrator.unwrap_or(d.integrator),
            points_per_cycle: self.points_per_cycle.unwrap_or(d.points_per_cycle),
            dimensionless: self.dimensionless,
            probes: self.probes.clone(),
            switch_depth: match (self.switch, self.switch_depth) {
                (_, Some(k)) => k,
                (true, None) => 1,
                (false, None) => 0,
            },
            ..d
        };
        if !(1..=CONTINUE_MAX_PERIOD).contains(&spec.period) {
            return Err(format!(
                "--period must be 1 to {CONTINUE_MAX_PERIOD} mesh periods"
            ));
        }
        if spec.switch_depth > CONTINUE_MAX_SWITCH_DEPTH
            || spec.period << spec.switch_depth > CONTINUE_MAX_PERIOD
        {
            return Err(format!(
                "--switch-depth must be 0 to {CONTINUE_MAX_SWITCH_DEPTH}, and the deepest branch's period ({} x 2^{}) at most {CONTINUE_MAX_PERIOD} mesh periods",
                spec.period, spec.switch_depth
            ));
        }
        if spec.points_per_cycle < 4 || spec.points_per_cycle > 100_000 {
            return Err("--points-per-cycle must be 4 to 100000".into());
        }
        if spec.max_points == 0 || spec.max_points > 100_000 {
            return Err("--max-points must be 1 to 100000".into());
        }
        if spec.integrator == Integrator::Rk45 {
            return Err(
                "continuation needs a fixed-step integrator: give --integrator rk4 or newmark"
                    .into(),
            );
        }
        Ok(spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `gear simulate`'s flags: `--discard N` without `--cycles` integrates N more than
    /// the kept cycles (50 by default); laid over a block's `cycles = 300, discard = 200`,
    /// a flag not given keeps the block's value and `--keep` wins.
    #[test]
    fn simulate_flags_over_a_block() {
        let flags = SimulateSettings {
            discard: Some(Discard::Cycles(30)),
            ..Default::default()
        };
        let run = flags.resolve().unwrap();
        assert_eq!((run.options.cycles, run.options.keep_cycles), (80, 50));
        let block = SimulateSettings {
            integrator: Some(Integrator::Rk45),
            tolerance: Some(1e-8),
            cycles: Some(300),
            discard: Some(Discard::Cycles(200)),
            ..Default::default()
        };
        let run = SimulateSettings::default().over(&block).resolve().unwrap();
        assert_eq!((run.options.cycles, run.options.keep_cycles), (300, 100));
        assert_eq!(run.options.integrator, Integrator::Rk45);
        let flags = SimulateSettings {
            cycles: Some(6),
            keep: Some(2),
            integrator: Some(Integrator::Newmark),
            ..Default::default()
        };
        let run = flags.over(&block).resolve().unwrap();
        assert_eq!((run.options.cycles, run.options.keep_cycles), (6, 2));
        assert_eq!(run.options.integrator, Integrator::Newmark);
        assert_eq!(run.options.tolerance, 1e-8);
    }

    /// The one cycle resolver, on the contracts both commands document: `gear simulate`
    /// keeps the last 50 cycles (`--keep`'s default) and runs `--discard N` more; a
    /// sweep's step keeps a quarter of its cycles (`--discard`'s default: three quarters
    /// of --cycles). At the default 200 cycles the two agree.
    #[test]
    fn one_resolver_two_documented_defaults() {
        let given = |cycles, keep, discard| CycleCounts {
            cycles,
            keep,
            discard,
        };
        let window = |c: CycleCounts, k| {
            let w = c.resolve(k);
            (w.cycles, w.discard, w.keep)
        };
        let none = CycleCounts::default();
        assert_eq!(window(none, KeptByDefault::SIMULATE), (200, 150, 50));
        assert_eq!(window(none, KeptByDefault::SWEEP), (200, 150, 50));
        let c40 = given(Some(40), None, None);
        assert_eq!(window(c40, KeptByDefault::SWEEP), (40, 30, 10));
        // 50 kept of 40 cycles: the range check's error (`--keep 50: give 1 to 40`).
        assert_eq!(window(c40, KeptByDefault::SIMULATE), (40, 0, 50));
        let d30 = given(None, None, Some(Discard::Cycles(30)));
        assert_eq!(window(d30, KeptByDefault::SIMULATE), (80, 30, 50));
        assert_eq!(window(d30, KeptByDefault::SWEEP), (200, 30, 170));
        // A block's `discard = 30, keep = 20` is 50 cycles for both.
        let pair = given(None, Some(20), Some(Discard::Cycles(30)));
        assert_eq!(window(pair, KeptByDefault::SWEEP), (50, 30, 20));
        assert_eq!(window(pair, KeptByDefault::SIMULATE), (50, 30, 20));
        // The flags over a block: the highest layer that gives a total gives it, the
        // highest that gives `keep` or `discard` gives the window.
        let block = given(Some(300), None, Some(Discard::Cycles(200)));
        let flags = given(Some(6), Some(2), None);
        assert_eq!(flags.over(block), given(Some(6), Some(2), None));
        let flags = given(None, None, Some(Discard::Cycles(50)));
        let w = flags.over(block).resolve(KeptByDefault::SWEEP);
        assert_eq!((w.cycles, w.discard, w.keep), (300, 50, 250));
        // `--discard auto` over a block's `keep = 20`: the block's kept count stays.
        let flags = given(None, None, Some(Discard::Auto));
        let w = flags
            .over(given(None, Some(20), None))
            .resolve(KeptByDefault::SWEEP);
        assert!(w.auto);
        assert_eq!((w.cycles, w.discard, w.keep), (200, 180, 20));
        // A discarded count that leaves nothing is refused in words.
        let all = given(Some(10), None, Some(Discard::Cycles(10))).resolve(KeptByDefault::SWEEP);
        assert_eq!(
            all.check().unwrap_err(),
            "--discard 10 leaves no kept cycle of --cycles 10"
        );
    }

    /// A setting out of range is the flag's usage error, whoever gave it.
    #[test]
    fn out_of_range_settings_name_the_flag() {
        let flags = SimulateSettings {
            cycles: Some(10),
            keep: Some(11),
            ..Default::default()
        };
        assert_eq!(
            flags.resolve().unwrap_err(),
            "--keep 11: give 1 to 10 kept cycles (at most --cycles)"
        );
        let campbell = CampbellSettings {
            steps: Some(1),
            ..Default::default()
        };
        assert!(campbell.resolve(0.0).unwrap_err().starts_with("--steps"));
    }

    /// A block written as property and text pairs, without a model: a text that reads
    /// as a number is a number, any other a word (as a checked item gives them).
    struct Props<'a>(&'a [(&'a str, &'a str)]);

    impl AnalysisBlock for Props<'_> {
        fn number(&self, prop: &str) -> Option<f64> {
            let (_, text) = self.0.iter().find(|(k, _)| *k == prop)?;
            text.parse().ok()
        }
        fn word(&self, prop: &str) -> Option<&str> {
            let (_, text) = self.0.iter().find(|(k, _)| *k == prop)?;
            text.parse::<f64>().is_err().then_some(*text)
        }
    }

    /// Every analysis type of the schema is a kind whose word reads back, and a block of
    /// another type is none.
    #[test]
    fn every_schema_type_is_an_analysis() {
        for &word in crate::schema::ANALYSIS_TYPES {
            let block = Props(&[("type", word)]);
            assert_eq!(Analysis::from_block(&block).map(|a| a.kind()), Some(word));
        }
        assert!(Analysis::from_block(&Props(&[("type", "transient")])).is_none());
        assert!(Analysis::from_block(&Props(&[("speed", "100")])).is_none());
    }

    /// A block's settings read from its properties alone: counts, switches, words.
    #[test]
    fn settings_read_a_block() {
        let block = Props(&[
            ("type", "sweep"),
            ("steps", "3"),
            ("discard", "auto"),
            ("integrator", "rk45"),
            ("lyapunov", "on"),
            ("direction", "both"),
        ]);
        let Some(Analysis::Sweep(s)) = Analysis::from_block(&block) else {
            panic!("not a sweep")
        };
        assert_eq!(s.param, Some(SweepParam::Speed));
        assert_eq!((s.steps, s.discard), (Some(3), Some(Discard::Auto)));
        assert_eq!(s.integrator, Some(Integrator::Rk45));
        assert_eq!(s.direction, Some(Direction::Both));
        assert!(s.lyapunov && !s.dimensionless);
        let modes = ModesSettings::from_block(&Props(&[("count", "4"), ("undamped", "true")]));
        assert_eq!(
            (modes.count, modes.undamped, modes.speed),
            (Some(4), true, None)
        );
    }

    /// The integrator's word is read in one place, and every integrator reads back.
    #[test]
    fn integrator_words_round_trip() {
        for i in [Integrator::Newmark, Integrator::Rk4, Integrator::Rk45] {
            assert_eq!(Integrator::parse(i.name()), Some(i));
        }
        assert_eq!(Integrator::parse("euler"), None);
    }
}
