// Pinocchio side of the sat7 speed comparison (issue 6 item 4): the same model, inputs and bench
// names as benches/sat7.rs. Built by benches/pinocchio/build.sh, run by compare.sh.
//
//   bench [--urdf PATH] [--json] [--batches N] [--target-us US]
//
// Prints one line per bench, `name median_ns` (ns per call, median over the batches), then the
// sanity numbers as `# sanity ...` lines (not timed). With --json, one JSON object instead.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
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
  };

  int g_batches = 30;
  double g_target_us = 2000.0; // wall time of one batch

  // Warm up (1000 calls, timed: N = g_target_us / the warm-up's mean, so one batch lasts about
  // g_target_us; 1000 calls amortize a preemption), then the median over g_batches batches of
  // the mean ns per call.
  Result time_it(const std::string & name, const std::function<void()> & f)
  {
    for (int i = 0; i < 100; ++i)
      f();
    const int warm = 1000;
    const auto w0 = Clock::now();
    for (int i = 0; i < warm; ++i)
      f();
    const double warm_ns = std::chrono::duration<double, std::nano>(Clock::now() - w0).count();
    const long n = std::max(1L, (long)(g_target_us * 1e3 / std::max(warm_ns / warm, 1e-3)));
    std::vector<double> per_call(g_batches);
    for (int b = 0; b < g_batches; ++b)
    {
      const auto t0 = Clock::now();
      for (long i = 0; i < n; ++i)
        f();
      per_call[b] = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / n;
    }
    std::sort(per_call.begin(), per_call.end());
    const double med = g_batches % 2 ? per_call[g_batches / 2]
                                     : 0.5 * (per_call[g_batches / 2 - 1] + per_call[g_batches / 2]);
    return {name, med, n};
  }

  // benches/sat7.rs inputs.
  const double Q7[7] = {0.1, -0.9, 0.7, 1.1, -0.3, 0.5, 0.2};
  const double V7[7] = {0.3, 0.1, -0.2, 0.4, -0.5, 0.6, 0.1};
  const double A7[7] = {1.0, -0.5, 0.2, 0.3, 0.7, -0.1, 0.4};
  const double VB[6] = {0.05, -0.02, 0.03, 0.01, 0.02, -0.01};
  const double AB[6] = {0.1, 0.2, -0.1, 0.05, -0.02, 0.03};

  struct Inputs
  {
    Eigen::VectorXd q, v, a;
  };

  // Fixed base: q, v, a of the arm. Floating (free flyer): q = [identity base pose
  // (x y z qx qy qz qw); arm], v and a start with the base twist in the base frame
  // (linear, angular) as in the Rust bench.
  Inputs make_inputs(const pin::Model & model, bool floating)
  {
    Inputs in{Eigen::VectorXd(model.nq), Eigen::VectorXd(model.nv), Eigen::VectorXd(model.nv)};
    int iq = 0, iv = 0;
    if (floating)
    {
      in.q.head<7>() << 0, 0, 0, 0, 0, 0, 1;
      for (int i = 0; i < 6; ++i)
      {
        in.v[i] = VB[i];
        in.a[i] = AB[i];
      }
      iq = 7;
      iv = 6;
    }
    for (int i = 0; i < 7; ++i)
    {
      in.q[iq + i] = Q7[i];
      in.v[iv + i] = V7[i];
      in.a[iv + i] = A7[i];
    }
    return in;
  }

  void symmetrize_from_upper(Eigen::MatrixXd & M)
  {
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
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
    std::fprintf(
      stderr, "usage: %s [--urdf PATH] [--json] [--batches N] [--target-us US]\n  default URDF: %s\n",
      argv0, SAT7_URDF);
  }
} // namespace

int main(int argc, char ** argv)
{
  std::string urdf = SAT7_URDF;
  bool json = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--json")
      json = true;
    else if (a == "--urdf" && i + 1 < argc)
      urdf = argv[++i];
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

  std::vector<Result> results;
  std::vector<std::string> sanity;
  auto add_sanity = [&](const std::string & what, double x) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s %.12g", what.c_str(), x);
    sanity.push_back(buf);
  };

  pin::Model fixed_model, floating_model;
  try
  {
    pin::urdf::buildModel(urdf, fixed_model);
    pin::urdf::buildModel(urdf, pin::JointModelFreeFlyer(), floating_model);
    // spacearm's convention: gravity [0, 0, -9.81] for a fixed base, zero for a floating one (in
    // orbit). Pinocchio's default is -9.81 for both; zero it for the floating model so the
    // sanity numbers match (the amount of work does not change).
    floating_model.gravity.setZero();
  }
  catch (const std::exception & e)
  {
    std::fprintf(stderr, "error: cannot load %s: %s\n", urdf.c_str(), e.what());
    return 1;
  }

  for (int floating = 0; floating < 2; ++floating)
  {
    const pin::Model & model = floating ? floating_model : fixed_model;
    const std::string id = floating ? "sat7_floating" : "sat7_fixed";
    if (!model.existFrame("hand"))
    {
      std::fprintf(stderr, "error: no frame \"hand\" in %s\n", urdf.c_str());
      return 1;
    }
    const pin::FrameIndex hand = model.getFrameId("hand");
    pin::Data data(model);
    const Inputs in = make_inputs(model, floating);
    const int arm0 = floating ? 6 : 0; // first arm joint in v
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv);
    J.setZero();

    // Sanity numbers (not timed), to compare with spacearm by eye.
    add_sanity("nq/" + id, model.nq);
    add_sanity("nv/" + id, model.nv);
    add_sanity("gravity_z/" + id, model.gravity.linear()[2]);
    const Eigen::VectorXd tau = pin::rnea(model, data, in.q, in.v, in.a);
    add_sanity("rnea_tau[" + std::to_string(arm0) + "]/" + id, tau[arm0]);
    add_sanity("rnea_tau[" + std::to_string(arm0 + 6) + "]/" + id, tau[arm0 + 6]);
    Eigen::MatrixXd M = pin::crba(model, data, in.q);
    add_sanity("crba_lower_untouched(M(nv-1,0)==0)/" + id, M(model.nv - 1, 0) == 0.0);
    symmetrize_from_upper(M);
    add_sanity("crba_M(0,0)/" + id, M(0, 0));
    if (arm0 != 0)
      add_sanity("crba_M(" + std::to_string(arm0) + "," + std::to_string(arm0) + ")/" + id, M(arm0, arm0));
    const Eigen::VectorXd ddq = pin::aba(model, data, in.q, in.v, in.a);
    add_sanity("aba_ddq[" + std::to_string(arm0) + "]/" + id, ddq[arm0]);
    // rnea(q, v, aba(q, v, tau)) == tau: the ABA input is a torque (spacearm's convention too).
    const Eigen::VectorXd tau_back = pin::rnea(model, data, in.q, in.v, ddq);
    add_sanity("aba_roundtrip_err/" + id, (tau_back - in.a).cwiseAbs().maxCoeff());
    pin::computeFrameJacobian(model, data, in.q, hand, pin::LOCAL_WORLD_ALIGNED, J);
    add_sanity("jacobian_J(0," + std::to_string(arm0) + ")/" + id, J(0, arm0));
    add_sanity("jacobian_J(5," + std::to_string(model.nv - 1) + ")/" + id, J(5, model.nv - 1));
    pin::framesForwardKinematics(model, data, in.q);
    const Eigen::Vector3d hand_pos = data.oMf[hand].translation();
    add_sanity("hand_x/" + id, hand_pos[0]);
    add_sanity("hand_y/" + id, hand_pos[1]);
    add_sanity("hand_z/" + id, hand_pos[2]);

    const Eigen::VectorXd &q = in.q, &v = in.v, &a = in.a;
    results.push_back(time_it("rnea/" + id, [&] {
      escape(q.data());
      pin::rnea(model, data, q, v, a);
      escape(data.tau.data());
    }));
    results.push_back(time_it("crba/" + id, [&] {
      escape(q.data());
      pin::crba(model, data, q); // the C++ default: Convention::LOCAL, upper triangle only
      escape(data.M.data());
    }));
    results.push_back(time_it("crba_world/" + id, [&] {
      escape(q.data());
      pin::crba(model, data, q, pin::Convention::WORLD); // upper triangle only
      escape(data.M.data());
    }));
    results.push_back(time_it("crba_symmetric/" + id, [&] {
      escape(q.data());
      pin::crba(model, data, q);
      data.M.triangularView<Eigen::StrictlyLower>() =
        data.M.transpose().triangularView<Eigen::StrictlyLower>();
      escape(data.M.data());
    }));
    results.push_back(time_it("aba/" + id, [&] {
      escape(q.data());
      pin::aba(model, data, q, v, a); // the C++ default: Convention::LOCAL
      escape(data.ddq.data());
    }));
    results.push_back(time_it("aba_world/" + id, [&] {
      escape(q.data());
      pin::aba(model, data, q, v, a, pin::Convention::WORLD);
      escape(data.ddq.data());
    }));
    results.push_back(time_it("jacobian/" + id, [&] {
      escape(q.data());
      pin::computeFrameJacobian(model, data, q, hand, pin::LOCAL_WORLD_ALIGNED, J);
      escape(J.data());
    }));
  }

  {
    const pin::Model & model = floating_model;
    pin::Data data(model);
    const pin::FrameIndex hand = model.getFrameId("hand");
    const Inputs in = make_inputs(model, true);
    JStarHStar js(model);
    js(model, data, in.q, hand);
    add_sanity("jstar_J*(0,0)/sat7", js.Jstar(0, 0));
    add_sanity("jstar_J*(5,6)/sat7", js.Jstar(5, 6));
    add_sanity("hstar_H*(0,0)/sat7", js.Hstar(0, 0));
    add_sanity("hstar_H*(6,6)/sat7", js.Hstar(6, 6));
    add_sanity("hstar_asymmetry/sat7", (js.Hstar - js.Hstar.transpose()).cwiseAbs().maxCoeff());
    const Eigen::VectorXd & q = in.q;
    results.push_back(time_it("jstar_hstar/sat7", [&] {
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
    std::printf("  \"batches\": %d,\n  \"results\": {\n", g_batches);
    for (size_t i = 0; i < results.size(); ++i)
      std::printf("    \"%s\": {\"median_ns\": %.3f, \"calls_per_batch\": %ld}%s\n",
                  json_escape(results[i].name).c_str(), results[i].median_ns,
                  results[i].calls_per_batch, i + 1 < results.size() ? "," : "");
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
    for (const auto & s : sanity)
      std::printf("# sanity %s\n", s.c_str());
  }
  return 0;
}
