// The Python module `loopsmith` (pybind11): the library's own calls, with numpy in and out.
// Plants and compensators are given as (num, den) sequences (descending powers of s), as the
// module's Plant and Compensator (read from files), or as any object with `num` and `den` (a
// python-control TransferFunction, whose SISO num[0][0] and den[0][0] are taken). Errors are
// the module's exceptions, with the tools' messages: InputError, UsageError, NumericalError
// (all LoopsmithError).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <vector>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/design/compensator_design.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/discrete_compensator.hpp"

namespace py = pybind11;
using namespace loopsmith;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<double> doubles(py::handle h, const char* what) {
  Array a;
  try {
    a = Array::ensure(h);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 1)
    throw UsageError(fmt::format("{} must be a sequence of numbers (descending powers of s)", what));
  std::vector<double> v(a.data(), a.data() + a.size());
  for (double x : v)
    if (!std::isfinite(x)) throw UsageError(fmt::format("{} holds {}: coefficients must be finite", what, x));
  return v;
}

// (num, den), an object with num/den (python-control: num[0][0]), or a Plant/Compensator.
lti::TransferFunction tf_of(py::handle h, const char* what, double* delay_s = nullptr) {
  py::object num, den;
  if (py::hasattr(h, "num") && py::hasattr(h, "den")) {
    num = h.attr("num");
    den = h.attr("den");
    if (py::hasattr(h, "dt")) {
      const py::object dt = h.attr("dt");
      if (!dt.is_none() && !(py::isinstance<py::int_>(dt) && dt.cast<long>() == 0) &&
          !(py::isinstance<py::float_>(dt) && dt.cast<double>() == 0.0))
        throw UsageError(fmt::format("{} is a discrete-time transfer function (dt = {}): give the continuous plant and "
                                     "the sample rate",
                                     what, py::str(dt).cast<std::string>()));
    }
    auto siso = [&](py::object& o) {
      while (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
        py::sequence s = o.cast<py::sequence>();
        if (s.size() == 0) break;
        py::object first = s[0];
        if (!(py::isinstance<py::list>(first) || py::isinstance<py::tuple>(first) || py::isinstance<py::array>(first))) break;
        if (s.size() != 1) throw UsageError(fmt::format("{} is not SISO (one input, one output)", what));
        o = first;
      }
    };
    siso(num);
    siso(den);
    if (delay_s && py::hasattr(h, "delay_s")) *delay_s = h.attr("delay_s").cast<double>();
  } else if (py::isinstance<py::sequence>(h) && !py::isinstance<py::str>(h) && py::len(h) == 2) {
    py::sequence s = h.cast<py::sequence>();
    num = s[0];
    den = s[1];
  } else {
    throw UsageError(fmt::format("{} must be (num, den), a loopsmith Plant or Compensator, or an object with num and den",
                                 what));
  }
  const auto n = doubles(num, what), d = doubles(den, what);
  return io::checked_transfer_function(n, d, "<python>", 0, what);
}

model::Plant plant_of(py::handle h, const std::string& name) {
  if (py::isinstance<model::Plant>(h)) return h.cast<model::Plant>();
  model::Plant p;
  p.name = name;
  p.tf = tf_of(h, "plant", &p.delay_s);
  model::require_delay(p.delay_s, "plant.delay_s");
  return p;
}

// A sequence of plants, or (nums, dens): two 2-D arrays of coefficients, one plant a row.
std::vector<model::Plant> plants_of(py::handle h) {
  std::vector<model::Plant> ps;
  if (py::isinstance<py::tuple>(h) && py::len(h) == 2) {
    py::tuple t = h.cast<py::tuple>();
    if (py::isinstance<py::array>(t[0]) && py::isinstance<py::array>(t[1]) && py::array(t[0]).ndim() == 2 &&
        py::array(t[1]).ndim() == 2) {
      const Array nums = Array::ensure(t[0]), dens = Array::ensure(t[1]);
      if (!nums || !dens || nums.shape(0) != dens.shape(0))
        throw UsageError("(nums, dens): two 2-D arrays of numbers with one row a plant, as many rows in each");
      ps.reserve(static_cast<std::size_t>(nums.shape(0)));
      for (py::ssize_t i = 0; i < nums.shape(0); ++i) {
        // A row of a lower degree is padded with leading zeros: they are dropped.
        auto row = [&](const Array& a) {
          const double* b = a.data(i, 0);
          const double* e = b + a.shape(1);
          while (b + 1 < e && *b == 0.0) ++b;
          return std::vector<double>(b, e);
        };
        const std::vector<double> n = row(nums), d = row(dens);
        model::Plant p;
        p.name = fmt::format("plant {}", i + 1);
        p.tf = io::checked_transfer_function(n, d, "<python>", 0, p.name);
        ps.push_back(std::move(p));
      }
      return ps;
    }
  }
  for (py::handle x : h) ps.push_back(plant_of(x, fmt::format("plant {}", ps.size() + 1)));
  return ps;
}

model::Compensator compensator_of(py::handle h) {
  if (py::isinstance<model::Compensator>(h)) return h.cast<model::Compensator>();
  model::Compensator c;
  c.form = model::Compensator::Form::kPolynomial;
  c.tf = tf_of(h, "compensator", &c.delay_s);
  return c;
}

double rate_of(const py::object& r) {
  if (r.is_none()) return 0.0;
  const double v = r.cast<double>();
  if (!(v > 0.0 && std::isfinite(v))) throw UsageError(fmt::format("sample_rate_hz {} must be a positive rate in Hz", v));
  return v;
}

py::array_t<double> array_of(const std::vector<double>& v) { return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data()); }

// The sections as an (n, 5) array of [b0, b1, b2, a1, a2] rows.
py::array_t<double> sections_array(const model::DiscreteCompensator& d) {
  py::array_t<double> a({static_cast<py::ssize_t>(d.sections.size()), py::ssize_t{5}});
  for (std::size_t i = 0; i < d.sections.size(); ++i) {
    const auto& c = d.sections[i];
    const double row[5] = {c.b0, c.b1, c.b2, c.a1, c.a2};
    for (py::ssize_t k = 0; k < 5; ++k) a.mutable_at(static_cast<py::ssize_t>(i), k) = row[k];
  }
  return a;
}

py::dict margins_dict(const analysis::LoopResult& l) {
  const lti::Margins& m = l.margins;
  py::dict d;
  d["name"] = l.name;
  d["gain_margin_db"] = m.gain_margin_db;
  d["w_phase_crossover_rad_s"] = m.w_phase_crossover_rad_s;
  d["phase_margin_deg"] = m.phase_margin_deg;
  d["w_gain_crossover_rad_s"] = m.w_gain_crossover_rad_s;
  d["delay_margin_s"] = m.delay_margin_s;
  d["ms_db"] = m.ms_db;
  d["w_ms_rad_s"] = m.w_ms_rad_s;
  d["closed_loop_stable"] = m.closed_loop_stable;
  py::list gains, phases;
  for (const auto& c : m.gain_crossings) {
    py::dict x;
    x["w_rad_s"] = c.w_rad_s;
    x["phase_margin_deg"] = c.phase_margin_deg;
    gains.append(x);
  }
  for (const auto& c : m.phase_crossings) {
    py::dict x;
    x["w_rad_s"] = c.w_rad_s;
    x["gain_margin_db"] = c.gain_margin_db;
    phases.append(x);
  }
  py::dict cr;
  cr["gain"] = gains;
  cr["phase"] = phases;
  d["crossings"] = cr;
  return d;
}

analysis::NicholsResult run_margins(const std::vector<model::Plant>& plants, const py::object& compensator,
                                    const py::object& sample_rate_hz) {
  analysis::NicholsOptions opt;
  opt.sample_rate_hz = rate_of(sample_rate_hz);
  std::optional<model::Compensator> c;
  if (!compensator.is_none()) {
    c = compensator_of(compensator);
    opt.loop_delay_s = c->delay_s;
  }
  py::gil_scoped_release release;  // the loops run on the library's threads
  return analysis::analyze_nichols(plants, c ? &c->tf : nullptr, opt);
}

}  // namespace

PYBIND11_MODULE(loopsmith, m) {
  m.doc() = "loopsmith: identification and compensation of servo joints (margins, drive peak, limit cycles, "
            "discretization, plant fits, plant sets and gain files)";
  static py::exception<Error> base(m, "LoopsmithError");
  static py::exception<InputError> input(m, "InputError", base.ptr());
  static py::exception<UsageError> usage(m, "UsageError", base.ptr());
  static py::exception<NumericalError> numerical(m, "NumericalError", base.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input(e.what());
    } catch (const UsageError& e) {
      usage(e.what());
    } catch (const NumericalError& e) {
      numerical(e.what());
    } catch (const Error& e) {
      base(e.what());
    }
  });

  py::class_<model::Plant>(m, "Plant", "A plant of a plant set: position [rad] over command [counts].")
      .def(py::init([](py::object num, py::object den, std::string name, double delay_s) {
             model::Plant p = plant_of(py::make_tuple(num, den), name);
             model::require_delay(delay_s, "Plant.delay_s");
             p.delay_s = delay_s;
             return p;
           }),
           py::arg("num"), py::arg("den"), py::arg("name") = "plant", py::arg("delay_s") = 0.0)
      .def_readonly("name", &model::Plant::name)
      .def_property_readonly("num", [](const model::Plant& p) { return array_of(p.tf.num().descending()); })
      .def_property_readonly("den", [](const model::Plant& p) { return array_of(p.tf.den().descending()); })
      .def_readonly("delay_s", &model::Plant::delay_s)
      .def("__repr__", [](const model::Plant& p) { return fmt::format("<loopsmith.Plant '{}'>", p.name); });

  py::class_<model::Compensator>(m, "Compensator", "A continuous compensator Gc(s).")
      .def_readonly("name", &model::Compensator::name)
      .def_property_readonly("num", [](const model::Compensator& c) { return array_of(c.tf.num().descending()); })
      .def_property_readonly("den", [](const model::Compensator& c) { return array_of(c.tf.den().descending()); })
      .def_readonly("delay_s", &model::Compensator::delay_s)
      .def("__repr__", [](const model::Compensator& c) { return fmt::format("<loopsmith.Compensator '{}'>", c.name); });

  m.def(
      "margins",
      [](py::object plant, py::object compensator, py::object sample_rate_hz) {
        const auto r = run_margins({plant_of(plant, "plant")}, compensator, sample_rate_hz);
        return margins_dict(r.loops.at(0));
      },
      py::arg("plant"), py::arg("compensator") = py::none(), py::arg("sample_rate_hz") = py::none(),
      "The exact margins of the loop Gc P (or P alone), continuous or sampled at sample_rate_hz as it runs: every "
      "figure of `nichols --json`.");

  m.def(
      "margins_batch",
      [](py::object plants, py::object compensator, py::object sample_rate_hz) {
        const auto r = run_margins(plants_of(plants), compensator, sample_rate_hz);
        const auto n = static_cast<py::ssize_t>(r.loops.size());
        py::array_t<double> gm(n), wpc(n), pm(n), wgc(n), dm(n), ms(n), wms(n);
        py::array_t<bool> stable(n);
        for (py::ssize_t i = 0; i < n; ++i) {
          const auto& mg = r.loops[static_cast<std::size_t>(i)].margins;
          gm.mutable_at(i) = mg.gain_margin_db;
          wpc.mutable_at(i) = mg.w_phase_crossover_rad_s;
          pm.mutable_at(i) = mg.phase_margin_deg;
          wgc.mutable_at(i) = mg.w_gain_crossover_rad_s;
          dm.mutable_at(i) = mg.delay_margin_s;
          ms.mutable_at(i) = mg.ms_db;
          wms.mutable_at(i) = mg.w_ms_rad_s;
          stable.mutable_at(i) = mg.closed_loop_stable;
        }
        py::dict d;
        d["gain_margin_db"] = gm;
        d["w_phase_crossover_rad_s"] = wpc;
        d["phase_margin_deg"] = pm;
        d["w_gain_crossover_rad_s"] = wgc;
        d["delay_margin_s"] = dm;
        d["ms_db"] = ms;
        d["w_ms_rad_s"] = wms;
        d["closed_loop_stable"] = stable;
        return d;
      },
      py::arg("plants"), py::arg("compensator") = py::none(), py::arg("sample_rate_hz") = py::none(),
      "margins() over many plants (on the library's threads): plants a sequence of plants, or (nums, dens), two 2-D "
      "arrays with one plant's coefficients a row (padded with leading zeros to one width); a dict of numpy arrays, "
      "one entry a plant.");

  m.def(
      "drive_peak",
      [](py::object plant, py::object compensator, py::object sample_rate_hz, double theta_max_rad, double limit_counts) {
        const model::Plant p = plant_of(plant, "plant");
        const model::Compensator c = compensator_of(compensator);
        analysis::DriveOptions o;
        o.sample_rate_hz = rate_of(sample_rate_hz);
        o.theta_max_rad = theta_max_rad;
        o.limit_counts = limit_counts;
        o.loop_delay_s = c.delay_s;
        o.validate();
        const auto r = analysis::analyze_drive({p}, c.tf, o).plants.at(0);
        py::dict d;
        d["peak_counts"] = r.peak_counts;
        d["peak_db"] = r.peak_db;
        d["w_peak_rad_s"] = r.w_peak_rad_s;
        d["margin_db"] = r.margin_db;
        d["closed_loop_stable"] = r.closed_loop_stable;
        d["pass"] = r.pass;
        return d;
      },
      py::arg("plant"), py::arg("compensator"), py::arg("sample_rate_hz") = py::none(),
      py::arg("theta_max_rad") = 5.0 * std::numbers::pi / 180.0, py::arg("limit_counts") = 1000.0,
      "The drive constraint ([HDTS] Eq. 2): the peak of |Gc / (1 + Gc P)| theta_max, exactly, and where.");

  m.def(
      "limit_cycles",
      [](py::object plant, py::object compensator, double coulomb_deflection_rad, double stiction_ratio,
         py::object sample_rate_hz, bool exact, bool simulate) {
        const model::Plant p = plant_of(plant, "plant");
        const model::Compensator c = compensator_of(compensator);
        analysis::LimitCycleAnalysisOptions o;
        o.sample_rate_hz = rate_of(sample_rate_hz);
        o.exact = exact;
        o.simulate = simulate;
        o.loop_delay_s = c.delay_s;
        const auto a =
            analysis::analyze_limit_cycles({p}, c, analysis::stick_slip_family(coulomb_deflection_rad, {stiction_ratio}), o);
        auto cycle = [](const analysis::ExactCycle& e) {
          py::dict d;
          d["found"] = e.found;
          d["amplitude_rad"] = e.amplitude_rad;
          d["joint_amplitude_rad"] = e.joint_amplitude_rad;
          d["w_rad_s"] = e.w_rad_s;
          d["stable"] = e.stable;
          d["period_samples"] = e.period_samples;
          d["note"] = e.note;
          return d;
        };
        py::list out;
        for (const auto& y : a.cases.at(0).result.cycles) {
          py::dict d;
          d["amplitude_rad"] = y.amplitude_rad;
          d["joint_amplitude_rad"] = y.joint_amplitude_rad;
          d["w_rad_s"] = y.w_rad_s;
          d["stable"] = y.stable;
          d["exact"] = y.exact ? py::object(cycle(*y.exact)) : py::none();
          d["simulated"] = y.simulated ? py::object(cycle(*y.simulated)) : py::none();
          out.append(d);
        }
        return out;
      },
      py::arg("plant"), py::arg("compensator"), py::arg("coulomb_deflection_rad") = 0.001,
      py::arg("stiction_ratio") = 1.5, py::arg("sample_rate_hz") = py::none(), py::arg("exact") = false,
      py::arg("simulate") = false,
      "Friction limit cycles of stick-slip with compliance by the describing function (and, sampled, the exact "
      "orbit and the simulated oscillation).");

  m.def(
      "discretize",
      [](py::object compensator, double sample_rate_hz, const std::string& method, double prewarp_rad_s) {
        const model::Compensator c = compensator_of(compensator);
        model::DiscretizeOptions o;
        o.method = model::discretization_from_string(method);
        o.prewarp_rad_s = prewarp_rad_s;
        const auto d = model::discretize(c, 1.0 / rate_of(py::float_(sample_rate_hz)), o);
        py::dict r;
        r["method"] = model::to_string(d.method);
        r["sections"] = sections_array(d);
        r["ki"] = d.ki;
        r["integral_rule"] = d.integral_rule == runtime::IntegralRule::kTrapezoidal ? "trapezoidal" : "forward_euler";
        return r;
      },
      py::arg("compensator"), py::arg("sample_rate_hz"), py::arg("method") = "tustin", py::arg("prewarp_rad_s") = 0.0,
      "The compensator as the loop runs it: second-order sections [b0, b1, b2, a1, a2] (a0 = 1) and the integral path.");

  m.def(
      "fit_plant",
      [](py::object t, py::object u, py::object y, py::object r, int zeros, int poles, int integrators,
         bool frequency_only) {
        model::LogTable table;
        table.source = "<python>";
        auto add = [&](const char* name, py::object v) {
          table.names.push_back(name);
          table.columns.push_back(doubles(v, name));
        };
        add("t", t);
        add("u", u);
        add("y", y);
        if (!r.is_none()) add("r", r);
        for (const auto& c : table.columns)
          if (c.size() != table.columns[0].size()) throw UsageError("t, u, y (and r) must have one length");
        table.lines.resize(table.columns[0].size());
        for (std::size_t k = 0; k < table.lines.size(); ++k) table.lines[k] = static_cast<int>(k + 1);
        ident::PlantFitJob job;
        job.fit.structure = {zeros, poles, integrators};
        job.frequency_only = frequency_only;
        const auto p = ident::fit_plant(table, "", "fit", job);
        const auto& f = p.fit;
        py::dict d;
        d["converged"] = f.converged;
        d["message"] = f.message;
        d["domain"] = f.domain;
        d["num"] = array_of(f.tf.num().descending());
        d["den"] = array_of(f.tf.den().descending());
        d["velocity_gain"] = f.velocity_gain;
        d["velocity_gain_stddev"] = f.velocity_gain_stddev;
        d["wn_rad_s"] = f.wn_rad_s;
        d["zeta"] = f.zeta;
        d["mag_error_db"] = f.mag_error_db;
        d["phase_error_deg"] = f.phase_error_deg;
        d["nrmse_fit_percent"] = f.nrmse_fit_percent;
        d["sample_rate_hz"] = p.sample_rate_hz;
        return d;
      },
      py::arg("t"), py::arg("u"), py::arg("y"), py::arg("r") = py::none(), py::arg("zeros") = 0, py::arg("poles") = 2,
      py::arg("integrators") = 1, py::arg("frequency_only") = false,
      "fit-plant on a log given as arrays (t [s], u [counts], y [rad], r [rad] for a closed-loop log).");

  m.def("read_plant_set", [](const std::string& path) { return io::read_plant_set(path).plants; }, py::arg("path"),
        "The plants of a plant set file (loopsmith-files(5)).");
  m.def("read_compensator", &io::read_compensator, py::arg("path"), "A compensator file's compensator.");

  m.def(
      "read_gain_file",
      [](const std::string& path) {
        const auto g = io::read_gain_file(path);
        py::list joints;
        for (const auto& j : g.joints) {
          py::dict d;
          d["name"] = j.name;
          d["sample_rate_hz"] = j.sample_rate_hz;
          d["compensator"] = j.compensator;
          d["sections"] = sections_array(j.discrete);
          d["ki"] = j.discrete.ki;
          d["method"] = model::to_string(j.discrete.method);
          d["output_limit_counts"] = j.output_limit_counts;
          d["integral_limit_counts"] = j.integral_limit_counts;
          d["integral_sign_change_factor"] = j.integral_sign_change_factor;
          d["compute_delay_samples"] = j.compute_delay_samples;
          joints.append(d);
        }
        return joints;
      },
      py::arg("path"), "The joints of a gain file: each one's design, sections and runtime settings.");

  m.def(
      "write_gain_file",
      [](const std::string& path, py::object plants, py::object compensator, double sample_rate_hz,
         const std::string& joint, const std::string& method, int compute_delay_samples, bool force) {
        const std::vector<model::Plant> ps = plants_of(plants);
        model::Compensator c = compensator_of(compensator);
        if (c.name.empty()) c.name = "given";
        design::CompensatorDesignOptions o;
        o.specs.sample_rate_hz = rate_of(py::float_(sample_rate_hz));
        o.specs.compute_delay_samples = compute_delay_samples;
        o.discretize.method = model::discretization_from_string(method);
        const auto d = design::design_compensator(ps, o, &c, nullptr);
        const bool written = d.pass() || force;
        if (written) {
          model::GainFile g;
          design::put_joint(g, design::gain_file_joint(d, o, design::RuntimeSettings{}, joint, "<python>"));
          io::write_file_atomically(path, io::format_gain_file(g));
        }
        py::dict r;
        r["pass"] = d.pass();
        r["written"] = written;
        r["binding"] = d.verdict().binding;
        return r;
      },
      py::arg("path"), py::arg("plants"), py::arg("compensator"), py::arg("sample_rate_hz"), py::arg("joint") = "joint",
      py::arg("method") = "fit", py::arg("compute_delay_samples") = 0, py::arg("force") = false,
      "design-comp --from: check the compensator on the plants as it runs at the rate, and write the gain file when "
      "it meets the default specs (or force).");
}
