//! Bearing coefficients given as tables over speed (`kx = table(speed = [...], value =
//! [...])`): each table's form (E1100), and every speed the model runs at by its own
//! text (the model's `speed`, the analysis blocks' `speed` and `from`..`to` of the
//! reference speed) inside each table's range at the bearing's shaft (E1101). Run after
//! the kinematics, which give each node's speed ratio. The `--speed` of a command is
//! checked at run time (`assemble::System::speed_outside_tables`).

use super::Checker;
use crate::diagnostics::{codes, Diagnostic};
use crate::lower::bearing_law::{SpeedTable, DAMPING_NAMES, STIFFNESS_NAMES};
use crate::model::{Checked, ModelItem};
use crate::render::number;
use crate::syntax::ast::Span;

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// A speed range the model runs at by its text: reference speeds (rad/s, signed) and the
/// span of the value that gives them.
struct RunSpeed {
    lo: f64,
    hi: f64,
    span: Span,
    what: String,
}

impl Checker {
    pub(super) fn bearing_tables(&mut self) {
        let bearings: Vec<ModelItem> = self
            .model
            .order
            .iter()
            .filter_map(|n| self.model.items.get(n))
            .filter(|it| it.kind == "bearing")
            .cloned()
            .collect();
        let speeds = self.run_speeds();
        for it in &bearings {
            let ratio = it
                .word("at")
                .and_then(|n| self.model.node_ratios.get(n))
                .copied()
                .unwrap_or(1.0);
            for name in STIFFNESS_NAMES.iter().chain(&DAMPING_NAMES) {
                let Some(c) = it.get(name) else { continue };
                let Some(table) = SpeedTable::of(c) else {
                    continue;
                };
                if self.table_form(it, name, c, &table) {
                    self.table_range(it, name, &table, ratio, &speeds);
                }
            }
        }
    }

    /// E1100: at least two speeds, strictly increasing, as many values. True when the
    /// table is well formed.
    fn table_form(&mut self, it: &ModelItem, name: &str, c: &Checked, t: &SpeedTable) -> bool {
        let problem = if t.speed.len() < 2 {
            Some("needs at least two speeds".to_string())
        } else if t.speed.len() != t.value.len() {
            Some(format!(
                "has {} speeds but {} value{}",
                t.speed.len(),
                t.value.len(),
                if t.value.len() == 1 { "" } else { "s" }
            ))
        } else {
            t.speed.windows(2).position(|w| w[1] <= w[0]).map(|i| {
                format!(
                    "has speeds that do not increase strictly (entry {} is not above entry {})",
                    i + 2,
                    i + 1
                )
            })
        };
        let Some(problem) = problem else {
            return true;
        };
        self.push(
            Diagnostic::error(
                codes::BEARING_TABLE,
                format!("the table of `{name}` of bearing `{}` {problem}", it.name),
            )
            .primary(c.span, "table over speed")
            .help("write `table(speed = [s1, s2, ...], value = [v1, v2, ...])` with increasing speeds and one value per speed"),
        );
        false
    }

    /// E1101: each speed range the model runs at, at the bearing's shaft, inside the table.
    fn table_range(
        &mut self,
        it: &ModelItem,
        name: &str,
        t: &SpeedTable,
        ratio: f64,
        speeds: &[RunSpeed],
    ) {
        let (tlo, thi) = t.range();
        let tol = 1e-9 * thi.abs().max(1.0);
        for s in speeds {
            // The shaft speed's magnitude over the signed range [lo, hi].
            let (a, b) = ((s.lo * ratio).abs(), (s.hi * ratio).abs());
            let low = if s.lo <= 0.0 && s.hi >= 0.0 {
                0.0
            } else {
                a.min(b)
            };
            let high = a.max(b);
            let outside = if low < tlo - tol {
                low
            } else if high > thi + tol {
                high
            } else {
                continue;
            };
            self.push(
                Diagnostic::error(
                    codes::BEARING_TABLE_RANGE,
                    format!(
                        "{} turns the shaft of bearing `{}` at {} rpm, outside the table of `{name}` ({} to {} rpm)",
                        s.what,
                        it.name,
                        number(outside * RPM),
                        number(tlo * RPM),
                        number(thi * RPM)
                    ),
                )
                .primary(s.span, "this speed")
                .secondary(t.span, "the bearing's table")
                .help("extend the table to the speeds the model runs at, or run inside the table's range"),
            );
        }
    }

    /// The reference speeds the model's text runs at: the model's `speed` (with a
    /// reference body) and each analysis block's `speed` and `from`..`to` (when they are
    /// speeds).
    fn run_speeds(&self) -> Vec<RunSpeed> {
        let mut out = Vec::new();
        let one = |c: &Checked, what: String| {
            c.si().map(|v| RunSpeed {
                lo: v,
                hi: v,
                span: c.span,
                what,
            })
        };
        for it in self
            .model
            .order
            .iter()
            .filter_map(|n| self.model.items.get(n))
        {
            match it.kind.as_str() {
                "model" if it.get("reference").is_some() => {
                    out.extend(
                        it.get("speed")
                            .and_then(|c| one(c, format!("the speed of model `{}`", it.name))),
                    );
                }
                "analysis" => {
                    let what = format!("analysis `{}`", it.name);
                    out.extend(it.get("speed").and_then(|c| one(c, what.clone())));
                    let speed_range = it.get("param").is_none();
                    if let (true, Some(f), Some(t)) = (speed_range, it.get("from"), it.get("to")) {
                        let dims = [f, t].map(|c| match &c.value {
                            crate::model::Value::Num(n) => n.dim == crate::units::Dim::SPEED,
                            _ => false,
                        });
                        if let (true, Some(a), Some(b)) = (dims == [true, true], f.si(), t.si()) {
                            out.push(RunSpeed {
                                lo: a.min(b),
                                hi: a.max(b),
                                span: f.span.join(t.span),
                                what,
                            });
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }
}
