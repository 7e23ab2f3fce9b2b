// Pinocchio side of the sat7 speed comparison (issue 6 item 4, issue 14): the model, the random
// states and the rows of benches/peers.rs (spacearm vs dynibo). Built by benches/pinocchio/build.sh,
// run by compare.sh.
//
//   bench [--urdf PATH] [--states-dir DIR | --fixed FILE --floating FILE] [--json]
//         [--batches N] [--target-us US]
//
// The states are the 1024 of spacearm_testutil::States::bench, written with spacearm's results by
// `cargo run -q -p spacearm-dynamics --example bench_states -- --base fixed|floating FILE`
// (default files: DIR/states_fixed.txt and DIR/states_floating.txt, DIR = target/pinocchio-bench).
// Before timing, every row is computed on every state and compared with spacearm's results in the
// file; a relative difference above 1e-9 aborts (exit 3). The model's gravity is the file's
// (dynibo's -9.80665 z for both bases, as in benches/peers.rs).
//
// Prints one line per bench, `name median_ns` (ns per call, median over the batches; each batch is
// whole passes over the states, one state per call, in the file's order), then `# check ...` and
// `# sanity ...` lines. With --json, one JSON object instead.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody/data.hpp"
#include "pinocchio/multibody/model.hpp"
#include "pinocchio/parsers/urdf.hpp"

#ifndef SAT7_URDF
#define SAT7_URDF "examples/models/sat7.urdf"
#endif
#ifndef STATES_DIR
#define STATES_DIR "target/pinocchio-bench"
#endif

namespace
{
  namespace pin = pinocchio;
  using Clock = std::chrono::steady_clock;

  // Keep the optimizer from hoisting or dropping the timed call (Google Benchmark's trick).
  template<typename T>
  inline void escape(T const * p)
  {
    asm volatile("" : : "g"(p) : "memory");
  }
  inline void clobber()
  {
    asm volatile("" : : : "memory");
  }

  struct Result
  {
    std::string name;
    double median_ns;
    long calls_per_batch;
    double min_ns, max_ns; // the fastest and slowest batch: a measure of the machine's noise
  };

  int g_batches = 30;
  double g_target_us = 5000.0; // wall time of one batch (benches/peers.rs: 5 ms)

  // One warm-up pass over the n states, one timed pass (passes per batch P = g_target_us / its
  // duration, at least 1), then g_batches batches of P passes; each pass calls f(0), ..., f(n-1)
  // in order. Returns the median over the batches of the mean ns per call.
  template<typename F>
  Result time_it(const std::string & name, int n, F && f)
  {
    for (int i = 0; i < n; ++i)
      f(i);
    const auto w0 = Clock::now();
    for (int i = 0; i < n; ++i)
      f(i);
    const double pass_ns = std::chrono::duration<double, std::nano>(Clock::now() - w0).count();
    const long passes = std::max(1L, std::lround(g_target_us * 1e3 / std::max(pass_ns, 1.0)));
    std::vector<double> per_call(g_batches);
    for (int b = 0; b < g_batches; ++b)
    {
      const auto t0 = Clock::now();
      for (long p = 0; p < passes; ++p)
        for (int i = 0; i < n; ++i)
          f(i);
      per_call[b] =
        std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / double(passes * n);
    }
    std::sort(per_call.begin(), per_call.end());
    const double med = g_batches % 2 ? per_call[g_batches / 2]
                                     : 0.5 * (per_call[g_batches / 2 - 1] + per_call[g_batches / 2]);
    return {name, med, passes * n, per_call.front(), per_call.back()};
  }

  // One state of the file, in Pinocchio's layout (floating: q prefixed by the identity base pose
  // [0 0 0, 0 0 0 1], position then quaternion xyzw; v and a as in the file, the base twist in the
  // base frame, linear first, Pinocchio's free-flyer layout), and spacearm's results on it.
  struct State
  {
    Eigen::VectorXd q, v, a, tau;
    Eigen::VectorXd rnea, mdiag, mupper, aba, gravity, coriolis, jacobian; // spacearm's
  };

  struct StateSet
  {
    std::string path, base;
    int nq = 0, nv = 0; // spacearm's (joints only in q)
    Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
    std::vector<State> states;
    // The timed inputs: a copy of each field of the states allocated in one run after reading
    // (compact in memory, as spacearm's flat `States` are; the reference results stay apart).
    std::vector<Eigen::VectorXd> q, v, a, tau;
    void compact()
    {
      q.reserve(states.size()), v.reserve(states.size()), a.reserve(states.size()),
        tau.reserve(states.size());
      for (const State & s : states)
        q.push_back(s.q);
      for (const State & s : states)
        v.push_back(s.v);
      for (const State & s : states)
        a.push_back(s.a);
      for (const State & s : states)
        tau.push_back(s.tau);
    }
  };
  // One timed call's inputs.
  struct In
  {
    const Eigen::VectorXd &q, &v, &a, &tau;
  };

  [[noreturn]] void fail(const std::string & msg)
  {
    throw std::runtime_error(msg);
  }

  // The format of crates/spacearm-dynamics/examples/bench_states.rs (version 1).
  StateSet read_states(const std::string & path)
  {
    std::ifstream in(path);
    if (!in)
      fail("cannot open " + path +
           " (write it with: cargo run -q -p spacearm-dynamics --example bench_states -- --base "
           "fixed|floating FILE)");
    // Drop comment lines, then read tokens.
    std::stringstream body;
    for (std::string line; std::getline(in, line);)
      if (line.empty() || line[0] != '#')
        body << line << '\n';
    StateSet s;
    s.path = path;
    auto key = [&](const char * want) {
      std::string k;
      if (!(body >> k) || k != want)
        fail(path + ": expected '" + want + "', got '" + k + "'");
    };
    auto number = [&](const char * what) {
      std::string t;
      if (!(body >> t))
        fail(path + ": truncated in " + what);
      char * end = nullptr;
      const double x = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0')
        fail(path + ": not a number in " + what + ": '" + t + "'");
      return x;
    };
    auto vec = [&](const char * k, int n) {
      key(k);
      Eigen::VectorXd x(n);
      for (int i = 0; i < n; ++i)
        x[i] = number(k);
      return x;
    };
    int version = 0;
    key("spacearm-bench-states");
    version = int(number("the version"));
    if (version != 1)
      fail(path + ": format version " + std::to_string(version) + ", this bench reads 1");
    key("base");
    body >> s.base;
    if (s.base != "fixed" && s.base != "floating")
      fail(path + ": base '" + s.base + "'");
    key("nq");
    s.nq = int(number("nq"));
    key("nv");
    s.nv = int(number("nv"));
    s.gravity = vec("gravity", 3);
    key("count");
    const int count = int(number("count"));
    const bool floating = s.base == "floating";
    const int nq = s.nq, nv = s.nv;
    if (nq <= 0 || nv != nq + (floating ? 6 : 0) || count <= 0)
      fail(path + ": inconsistent nq/nv/count");
    s.states.resize(count);
    for (int i = 0; i < count; ++i)
    {
      key("state");
      if (int(number("state")) != i)
        fail(path + ": states out of order at " + std::to_string(i));
      State & st = s.states[i];
      const Eigen::VectorXd q = vec("q", nq);
      st.q.resize(nq + (floating ? 7 : 0));
      if (floating)
        st.q.head<7>() << 0, 0, 0, 0, 0, 0, 1;
      st.q.tail(nq) = q;
      st.v = vec("v", nv);
      st.a = vec("a", nv);
      st.tau = vec("tau", nv);
      st.rnea = vec("rnea", nv);
      st.mdiag = vec("mdiag", nv);
      st.mupper = vec("mupper", nv * (nv + 1) / 2);
      st.aba = vec("aba", nv);
      st.gravity = vec("gravity_tau", nv);
      st.coriolis = vec("coriolis", nv);
      st.jacobian = vec("jacobian", 6 * nv);
    }
    std::string extra;
    if (body >> extra)
      fail(path + ": trailing '" + extra + "' after " + std::to_string(count) + " states");
    return s;
  }

  // Cross-check of one row: the largest |got - want| relative to max(1, max |want|) over the
  // states (benches/peers.rs's measure and tolerance).
  constexpr double TOL = 1e-9;
  struct Check
  {
    std::string name;
    int states = 0;
    double worst = 0;
    int worst_state = -1;
  };
  void check(Check & c, int i, const Eigen::VectorXd & got, const Eigen::VectorXd & want)
  {
    if (got.size() != want.size())
      fail(c.name + ", state " + std::to_string(i) + ": sizes differ");
    const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
    const double err = (got - want).cwiseAbs().maxCoeff() / scale;
    if (std::isnan(err) || err > c.worst)
    {
      c.worst = std::isnan(err) ? INFINITY : err;
      c.worst_state = i;
    }
  }

  // J* and H* (docs/theory.md §4.3) the way a Pinocchio user writes them: one crba, one frame Jacobian
  // (LOCAL_WORLD_ALIGNED at the hand), a fixed-size 6×6 LLT of H_b.
  struct JStarHStar
  {
    static constexpr int NB = 6;
    int n;
    Eigen::Matrix<double, 6, Eigen::Dynamic> J, X, Jstar;
    Eigen::MatrixXd Hstar;

    explicit JStarHStar(const pin::Model & model)
    : n(model.nv - NB)
    , J(6, model.nv)
    , X(6, model.nv - NB)
    , Jstar(6, model.nv - NB)
    , Hstar(model.nv - NB, model.nv - NB)
    {
      J.setZero();
    }

    void operator()(
      const pin::Model & model, pin::Data & data, const Eigen::VectorXd & q, pin::FrameIndex hand)
    {
      pin::crba(model, data, q); // upper triangle only
      pin::computeFrameJacobian(model, data, q, hand, pin::LOCAL_WORLD_ALIGNED, J);
      const auto & M = data.M;
      const Eigen::Matrix<double, 6, 6> Hb = M.topLeftCorner<6, 6>();
      const Eigen::LLT<Eigen::Matrix<double, 6, 6>, Eigen::Upper> llt(Hb);
      X = M.topRightCorner(NB, n); // H_bm
      llt.solveInPlace(X);         // H_b⁻¹ H_bm
      Jstar = J.rightCols(n);
      Jstar.noalias() -= J.leftCols<6>() * X;
      Hstar = M.bottomRightCorner(n, n).selfadjointView<Eigen::Upper>();
      Hstar.noalias() -= M.topRightCorner(NB, n).transpose() * X;
    }
  };

  std::string json_escape(const std::string & s)
  {
    std::string r;
    for (char c : s)
    {
      if (c == '"' || c == '\\')
        r += '\\';
      r += c;
    }
    return r;
  }

  void usage(const char * argv0)
  {
    std::fprintf(stderr,
                 "usage: %s [--urdf PATH] [--states-dir DIR | --fixed FILE --floating FILE] [--json]\n"
                 "          [--batches N] [--target-us US]\n"
                 "  defaults: --urdf %s --states-dir %s (states_fixed.txt, states_floating.txt)\n",
                 argv0, SAT7_URDF, STATES_DIR);
  }

  // Upper triangle of M row by row (the file's `mupper`).
  Eigen::VectorXd upper_rows(const Eigen::MatrixXd & M)
  {
    const Eigen::Index n = M.rows();
    Eigen::VectorXd x(n * (n + 1) / 2);
    Eigen::Index k = 0;
    for (Eigen::Index r = 0; r < n; ++r)
      for (Eigen::Index c = r; c < n; ++c)
        x[k++] = M(r, c);
    return x;
  }
  Eigen::VectorXd rows_of(const Eigen::Matrix<double, 6, Eigen::Dynamic> & J)
  {
    Eigen::VectorXd x(J.size());
    Eigen::Index k = 0;
    for (Eigen::Index r = 0; r < 6; ++r)
      for (Eigen::Index c = 0; c < J.cols(); ++c)
        x[k++] = J(r, c);
    return x;
  }
} // namespace

int main(int argc, char ** argv)
{
  std::string urdf = SAT7_URDF;
  std::string states_dir = STATES_DIR, fixed_file, floating_file;
  bool json = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--json")
      json = true;
    else if (a == "--urdf" && i + 1 < argc)
      urdf = argv[++i];
    else if (a == "--states-dir" && i + 1 < argc)
      states_dir = argv[++i];
    else if (a == "--fixed" && i + 1 < argc)
      fixed_file = argv[++i];
    else if (a == "--floating" && i + 1 < argc)
      floating_file = argv[++i];
    else if (a == "--batches" && i + 1 < argc)
      g_batches = std::max(1, std::atoi(argv[++i]));
    else if (a == "--target-us" && i + 1 < argc)
      g_target_us = std::max(1.0, std::atof(argv[++i]));
    else if (a == "-h" || a == "--help")
    {
      usage(argv[0]);
      return 0;
    }
    else
    {
      usage(argv[0]);
      return 2;
    }
  }
  if (fixed_file.empty())
    fixed_file = states_dir + "/states_fixed.txt";
  if (floating_file.empty())
    floating_file = states_dir + "/states_floating.txt";

  std::vector<Result> results;
  std::vector<Check> checks;
  std::vector<std::string> sanity;
  auto add_sanity = [&](const std::string & what, double x) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s %.12g", what.c_str(), x);
    sanity.push_back(buf);
  };

  pin::Model models[2];
  StateSet sets[2];
  try
  {
    sets[0] = read_states(fixed_file);
    sets[1] = read_states(floating_file);
    sets[0].compact();
    sets[1].compact();
    if (sets[0].base != "fixed" || sets[1].base != "floating")
      fail("the fixed/floating state files are swapped (" + fixed_file + ", " + floating_file + ")");
    pin::urdf::buildModel(urdf, models[0]);
    pin::urdf::buildModel(urdf, pin::JointModelFreeFlyer(), models[1]);
    // The gravity of the state files: dynibo's -9.80665 z for both bases, which benches/peers.rs
    // gives spacearm too (Pinocchio's default is -9.81 z for both; the work is the same).
    for (int f = 0; f < 2; ++f)
    {
      models[f].gravity.linear() = sets[f].gravity;
      models[f].gravity.angular().setZero();
    }
  }
  catch (const std::exception & e)
  {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  // First both bases are cross-checked on every state (timing = 0), then timed (timing = 1).
  for (int timing = 0; timing < 2; ++timing)
    for (int floating = 0; floating < 2; ++floating)
    {
      const pin::Model & model = models[floating];
      const StateSet & set = sets[floating];
      const std::vector<State> & S = set.states;
      const int n = int(S.size());
      const std::string id = floating ? "sat7_floating" : "sat7_fixed";
      if (!model.existFrame("hand"))
      {
        std::fprintf(stderr, "error: no frame \"hand\" in %s\n", urdf.c_str());
        return 1;
      }
      if (model.nq != int(S[0].q.size()) || model.nv != set.nv)
      {
        std::fprintf(stderr, "error: %s has nq %d, nv %d; Pinocchio's %s model nq %d, nv %d\n",
                     set.path.c_str(), int(S[0].q.size()), set.nv, id.c_str(), model.nq, model.nv);
        return 1;
      }
      const pin::FrameIndex hand = model.getFrameId("hand");
      pin::Data data(model);
      // C(q, v)v: nonLinearEffects (RNEA at a = 0) on a copy of the model with zero gravity.
      pin::Model model0 = model;
      model0.gravity.setZero();
      pin::Data data0(model0);
      Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv);
      J.setZero();

      if (!timing)
      {
        add_sanity("nq/" + id, model.nq);
        add_sanity("nv/" + id, model.nv);
        add_sanity("states/" + id, n);
        add_sanity("gravity_z/" + id, model.gravity.linear()[2]);

        // Cross-check every row on every state against spacearm's results (not timed).
        Check c_rnea{"rnea/" + id}, c_crba{"crba/" + id}, c_aba{"aba/" + id}, c_jac{"jacobian/" + id},
          c_grav{"gravity/" + id}, c_cor{"coriolis/" + id}, c_world{"crba_world,aba_world/" + id};
        double roundtrip = 0;
        for (int i = 0; i < n; ++i)
        {
          const State & s = S[i];
          check(c_rnea, i, pin::rnea(model, data, s.q, s.v, s.a), s.rnea);
          Eigen::MatrixXd M = pin::crba(model, data, s.q);
          check(c_crba, i, upper_rows(M), s.mupper);
          check(c_crba, i, M.diagonal(), s.mdiag);
          check(c_world, i, upper_rows(pin::crba(model, data, s.q, pin::Convention::WORLD)), s.mupper);
          const Eigen::VectorXd ddq = pin::aba(model, data, s.q, s.v, s.tau);
          check(c_aba, i, ddq, s.aba);
          check(c_world, i, pin::aba(model, data, s.q, s.v, s.tau, pin::Convention::WORLD), s.aba);
          roundtrip = std::max(
            roundtrip, (pin::rnea(model, data, s.q, s.v, ddq) - s.tau).cwiseAbs().maxCoeff());
          J.setZero();
          pin::computeFrameJacobian(model, data, s.q, hand, pin::LOCAL_WORLD_ALIGNED, J);
          check(c_jac, i, rows_of(J), s.jacobian);
          check(c_grav, i, pin::computeGeneralizedGravity(model, data, s.q), s.gravity);
          check(c_cor, i, pin::nonLinearEffects(model0, data0, s.q, s.v), s.coriolis);
        }
        for (Check * c : {&c_rnea, &c_crba, &c_world, &c_aba, &c_jac, &c_grav, &c_cor})
        {
          c->states = n;
          checks.push_back(*c);
        }
        add_sanity("aba_roundtrip_err/" + id, roundtrip);
        if (!floating)
          continue;
        // Both bases checked: abort on a disagreement before anything is timed.
        for (const Check & c : checks)
          if (!(c.worst <= TOL))
          {
            const bool fl = c.name.find("floating") != std::string::npos;
            const State & s = sets[fl].states[c.worst_state];
            std::fprintf(stderr,
                         "error: Pinocchio and spacearm disagree on %s: relative difference %.3e > %g "
                         "at state %d of %s (q = ",
                         c.name.c_str(), c.worst, TOL, c.worst_state, sets[fl].path.c_str());
            for (Eigen::Index k = 0; k < s.q.size(); ++k)
              std::fprintf(stderr, "%s%.17g", k ? " " : "", s.q[k]);
            std::fprintf(stderr, "); nothing timed\n");
            return 3;
          }
        continue;
      }

      results.push_back(time_it("rnea/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::rnea(model, data, s.q, s.v, s.a);
        escape(data.tau.data());
      }));
      results.push_back(time_it("crba/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::crba(model, data, s.q); // the C++ default: Convention::LOCAL, upper triangle only
        escape(data.M.data());
      }));
      results.push_back(time_it("crba_world/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::crba(model, data, s.q, pin::Convention::WORLD); // upper triangle only
        escape(data.M.data());
      }));
      results.push_back(time_it("crba_symmetric/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::crba(model, data, s.q);
        data.M.triangularView<Eigen::StrictlyLower>() =
          data.M.transpose().triangularView<Eigen::StrictlyLower>();
        escape(data.M.data());
      }));
      results.push_back(time_it("aba/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::aba(model, data, s.q, s.v, s.tau); // the C++ default: Convention::LOCAL
        escape(data.ddq.data());
      }));
      results.push_back(time_it("aba_world/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::aba(model, data, s.q, s.v, s.tau, pin::Convention::WORLD);
        escape(data.ddq.data());
      }));
      results.push_back(time_it("jacobian/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::computeFrameJacobian(model, data, s.q, hand, pin::LOCAL_WORLD_ALIGNED, J);
        escape(J.data());
      }));
      results.push_back(time_it("gravity/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::computeGeneralizedGravity(model, data, s.q);
        escape(data.g.data());
      }));
      results.push_back(time_it("coriolis/" + id, n, [&](int i) {
        const In s{set.q[i], set.v[i], set.a[i], set.tau[i]};
        escape(s.q.data());
        pin::nonLinearEffects(model0, data0, s.q, s.v); // zero-gravity model: C(q, v)v
        escape(data0.nle.data());
      }));
    }

  {
    const pin::Model & model = models[1];
    const std::vector<State> & S = sets[1].states;
    const int n = int(S.size());
    pin::Data data(model);
    const pin::FrameIndex hand = model.getFrameId("hand");
    JStarHStar js(model);
    double asym = 0;
    for (int i = 0; i < n; ++i)
    {
      js(model, data, sets[1].q[i], hand);
      asym = std::max(asym, (js.Hstar - js.Hstar.transpose()).cwiseAbs().maxCoeff());
    }
    add_sanity("hstar_asymmetry/sat7", asym);
    const std::vector<Eigen::VectorXd> & Q = sets[1].q;
    results.push_back(time_it("jstar_hstar/sat7", n, [&](int i) {
      const Eigen::VectorXd & q = Q[i];
      escape(q.data());
      js(model, data, q, hand);
      escape(js.Jstar.data());
      escape(js.Hstar.data());
      clobber();
    }));
  }

  if (json)
  {
    std::printf("{\n  \"pinocchio_version\": \"%s\",\n  \"template_instantiation\": %s,\n",
                PINOCCHIO_VERSION,
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
                "true"
#else
                "false"
#endif
    );
    std::printf("  \"batches\": %d,\n  \"states\": [\"%s\", \"%s\"],\n  \"results\": {\n", g_batches,
                json_escape(fixed_file).c_str(), json_escape(floating_file).c_str());
    for (size_t i = 0; i < results.size(); ++i)
      std::printf("    \"%s\": {\"median_ns\": %.3f, \"min_ns\": %.3f, \"max_ns\": %.3f, "
                  "\"calls_per_batch\": %ld}%s\n",
                  json_escape(results[i].name).c_str(), results[i].median_ns, results[i].min_ns,
                  results[i].max_ns, results[i].calls_per_batch, i + 1 < results.size() ? "," : "");
    std::printf("  },\n  \"checks\": {\n");
    for (size_t i = 0; i < checks.size(); ++i)
      std::printf("    \"%s\": {\"states\": %d, \"worst_relative_difference\": %.3e}%s\n",
                  json_escape(checks[i].name).c_str(), checks[i].states, checks[i].worst,
                  i + 1 < checks.size() ? "," : "");
    std::printf("  },\n  \"sanity\": {\n");
    for (size_t i = 0; i < sanity.size(); ++i)
    {
      const auto sp = sanity[i].rfind(' ');
      std::printf("    \"%s\": %s%s\n", json_escape(sanity[i].substr(0, sp)).c_str(),
                  sanity[i].substr(sp + 1).c_str(), i + 1 < sanity.size() ? "," : "");
    }
    std::printf("  }\n}\n");
  }
  else
  {
    for (const auto & r : results)
      std::printf("%s %.1f\n", r.name.c_str(), r.median_ns);
    for (const auto & r : results)
      std::printf("# range %s %.1f-%.1f (batch min-max ns per call)\n", r.name.c_str(), r.min_ns,
                  r.max_ns);
    for (const auto & c : checks)
      std::printf("# check %s states %d worst_relative_difference %.3e\n", c.name.c_str(), c.states,
                  c.worst);
    for (const auto & s : sanity)
      std::printf("# sanity %s\n", s.c_str());
  }
  return 0;
}
