// Benchmark of NNSF training iterations (Algorithm 1, the pooled SparseCode)
// on a 385,000 by 34 non-negative float64 matrix, k = 16.
//
// X is synthetic (seeded low-rank non-negative plus uniform noise, entries
// in about [0, 3]); the shape is what matters for speed. Reports, in one run:
//   - a naive Eigen implementation of the same iteration (GEMM products);
//   - per thread count, the memory floor: one chunked pass reading every
//     element of X (X^T 1) on the same threads, the fastest of iters x runs;
//   - the same for the bytes a row pass moves (X and U read, U' written);
//   - per thread count and step rule, ms per Algorithm 1 iteration (median
//     after warm-up, from the progress-callback timestamps), its mean (which
//     includes the extra passes of rejected steps), CPU time, row passes per
//     iteration and the fastest one-pass iteration; the best of --runs runs,
//     since on a shared machine other jobs only ever add time;
//   - a RESULT line: the default configuration (adaptive rule, all threads)
//     against the floor, the naive baseline and the target (<= 25 ms, <= 2x).
//
// Usage: nnsf_bench [--rows N] [--iters N] [--threads T] [--runs R]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <time.h>
#include <vector>

#include <Eigen/Core>

#include "core/factorization/sparse_coding.h"

namespace {

using Clock = std::chrono::steady_clock;
using toonstyle::nnsf::PackedMatrix;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// CPU time of the whole process (all threads): less sensitive than wall
// time to other jobs sharing the machine.
double CpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

PackedMatrix::RowMajor MakeData(Eigen::Index n, int d, int k) {
  std::srand(7);
  auto uni = [] { return static_cast<double>(std::rand()) / RAND_MAX; };
  Eigen::MatrixXd u0(n, k), v0(k, d);
  for (Eigen::Index i = 0; i < u0.size(); ++i) u0.data()[i] = uni() * (uni() < 0.3);
  for (Eigen::Index i = 0; i < v0.size(); ++i) v0.data()[i] = uni();
  PackedMatrix::RowMajor x = u0 * v0;
  x *= 2.9 / x.maxCoeff();
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] += 0.1 * uni();
  return x;
}

// The memory-bound floor: read every element of X once, in the row chunks
// the training pass uses, split over `threads` threads.
double StreamOnceMs(const PackedMatrix& x, int threads, int reps) {
  const Eigen::Index n = x.rows(), d = x.cols();
  std::vector<double> times;
  std::vector<Eigen::VectorXd> sums(threads, Eigen::VectorXd::Zero(d));
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    auto work = [&](int t) {
      Eigen::VectorXd s = Eigen::VectorXd::Zero(d);
      const Eigen::Index b = n * t / threads, e = n * (t + 1) / threads;
      for (Eigen::Index i = b; i < e; i += 2048) {
        const Eigen::Index m = std::min<Eigen::Index>(2048, e - i);
        s += x.data().middleRows(i, m).colwise().sum().transpose();
      }
      sums[t] = s;
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    times.push_back(Ms(t0, Clock::now()));
  }
  double check = 0;
  for (const auto& s : sums) check += s.sum();
  std::printf("  (checksum %.6g)\n", check);
  return *std::min_element(times.begin(), times.end());  // best: noise only adds
}

// The memory traffic of one row pass without its arithmetic: read X and U
// (n by k), write U' (n by k), in the same chunks and threads. Algorithm 1
// cannot beat this by more than the write-allocate reads that its
// streaming stores avoid.
double StreamPassBytesMs(const PackedMatrix& x, int k, int threads, int reps) {
  const Eigen::Index n = x.rows(), d = x.cols();
  using Rows = PackedMatrix::RowMajor;
  const Rows u = Rows::Constant(n, k, 0.25);
  Rows u_out(n, k);
  std::vector<double> times;
  std::vector<double> sums(threads);
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    auto work = [&](int t) {
      Eigen::VectorXd s = Eigen::VectorXd::Zero(d);
      const Eigen::Index b = n * t / threads, e = n * (t + 1) / threads;
      for (Eigen::Index i = b; i < e; i += 2048) {
        const Eigen::Index m = std::min<Eigen::Index>(2048, e - i);
        s += x.data().middleRows(i, m).colwise().sum().transpose();
        u_out.middleRows(i, m) = u.middleRows(i, m) * 0.5;
      }
      sums[t] = s.sum();
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    times.push_back(Ms(t0, Clock::now()));
  }
  double check = u_out.sum();
  for (double s : sums) check += s;
  std::printf("  (checksum %.6g)\n", check);
  return *std::min_element(times.begin(), times.end());
}

// Straightforward Eigen: one GEMM-backed expression per line of Algorithm 1
// (column-major X, as callers hold it), plus the objective computed directly.
double NaiveMs(const PackedMatrix& xp, int k, int reps) {
  const Eigen::MatrixXd x = xp.data();
  Eigen::MatrixXd u = Eigen::MatrixXd::Random(x.rows(), k).cwiseAbs();
  u = u.array().colwise() / u.rowwise().norm().array();
  Eigen::MatrixXd v = Eigen::MatrixXd::Random(k, x.cols()).cwiseAbs();
  const double alpha = 0.01;
  double xi = 1e-3, objective = 0;
  Eigen::MatrixXd r(x.rows(), x.cols()), g(x.rows(), k), utx(k, x.cols()), utu(k, k);
  std::vector<double> times;
  for (int rep = 0; rep < reps; ++rep) {
    const auto t0 = Clock::now();
    // noalias() products: a plain `u * v - x` makes Eigen pick its
    // coefficient-wise lazy product (inner size 16), ~20x slower still.
    r.noalias() = u * v;
    r -= x;
    g.noalias() = r * v.transpose();
    u = (u - xi * g).cwiseMax(0.0);
    u = u.array().colwise() / u.rowwise().norm().cwiseMax(1e-300).array();
    utx.noalias() = u.transpose() * x;
    utu.noalias() = u.transpose() * u;
    v = v.array() * utx.array() / ((utu * v).array() + alpha);
    r.noalias() = u * v;
    objective = 0.5 * (x - r).squaredNorm() + alpha * v.sum();
    times.push_back(Ms(t0, Clock::now()));
  }
  std::printf("  (naive objective %.6g)\n", objective);
  return Median(times);
}

struct Timing {
  double ms_per_iter = 0;       // median wall time of one iteration
  double mean_ms_per_iter = 0;  // includes the passes of rejected (halved) steps
  double cpu_ms_per_iter = 0;   // median, summed over threads
  double passes_per_iter = 0;   // mean row passes over X per iteration
  double best_one_pass_ms = 0;  // fastest iteration that made one pass (least disturbed)
  int iterations = 0;
  double final_objective = 0;
};

Timing TimeAlgorithm1(const PackedMatrix& x, int k, int threads,
                      toonstyle::nnsf::StepRule rule, int warmup, int iters) {
  toonstyle::nnsf::NnsfOptions o;
  o.rank = k;
  o.num_threads = threads;
  o.step_rule = rule;
  o.tol = 0;  // time a fixed number of iterations
  o.max_iter = warmup + iters;
  std::vector<Clock::time_point> stamps;
  std::vector<double> cpu;
  std::vector<int> passes;
  toonstyle::nnsf::Factors f;
  auto cb = [&](std::string_view, const toonstyle::nnsf::IterationRecord& r) {
    stamps.push_back(Clock::now());
    cpu.push_back(CpuMs());
    passes.push_back(r.passes);
    return true;
  };
  auto s = toonstyle::nnsf::SparseCode(x, o, &f, cb, "bench");
  if (!s.ok()) {
    std::fprintf(stderr, "SparseCode failed: %s\n", s.status().ToString().c_str());
    std::exit(1);
  }
  std::vector<double> per, per_cpu;
  Timing t;
  for (size_t i = warmup + 1; i < stamps.size(); ++i) {
    per.push_back(Ms(stamps[i - 1], stamps[i]));
    per_cpu.push_back(cpu[i] - cpu[i - 1]);
    t.passes_per_iter += passes[i];
    if (passes[i] == 1 && (t.best_one_pass_ms == 0 || per.back() < t.best_one_pass_ms))
      t.best_one_pass_ms = per.back();
  }
  for (double p : per) t.mean_ms_per_iter += p / per.size();
  t.passes_per_iter /= std::max<size_t>(1, per.size());
  t.ms_per_iter = Median(per);
  t.cpu_ms_per_iter = Median(per_cpu);
  t.iterations = s->iterations;
  t.final_objective = s->final_objective;
  return t;
}

// The best (lowest median) of `runs` timings: other jobs on a shared machine
// only ever add time.
Timing BestOf(const PackedMatrix& x, int k, int threads, toonstyle::nnsf::StepRule rule,
              int warmup, int iters, int runs) {
  Timing best;
  for (int r = 0; r < runs; ++r) {
    const Timing t = TimeAlgorithm1(x, k, threads, rule, warmup, iters);
    if (r == 0 || t.ms_per_iter < best.ms_per_iter) best = t;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  Eigen::Index rows = 385000;
  int iters = 20, max_threads = 2, runs = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--rows")) rows = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--iters")) iters = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) max_threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
  }
  using toonstyle::nnsf::StepRule;
  const int d = 34, k = 16, warmup = 3;
  max_threads = std::max(1, max_threads);
  runs = std::max(1, runs);
  auto packed = PackedMatrix::Create(MakeData(rows, d, k), "bench X");
  if (!packed.ok()) return 1;
  std::printf("NNSF bench: X %ld by %d float64 (%.1f MB), k = %d, kernel %s, hw threads %u\n",
              static_cast<long>(rows), d, rows * d * 8 / 1e6, k, toonstyle::nnsf::KernelName(),
              std::thread::hardware_concurrency());
  std::printf("%d timed iterations after %d warm-up; every figure is the best of %d runs\n",
              iters, warmup, runs);
  const double naive = NaiveMs(*packed, k, 5);
  std::printf("naive Eigen iteration (1 thread):     %8.2f ms\n", naive);
  double floor_default = 0;
  Timing default_timing;
  for (int t = 1; t <= max_threads; ++t) {
    const double floor_ms = StreamOnceMs(*packed, t, iters * runs);
    std::printf("threads %d: stream X once (floor):    %8.2f ms\n", t, floor_ms);
    const double bytes_ms = StreamPassBytesMs(*packed, k, t, iters);
    std::printf("threads %d: read X, U, write U' (no arithmetic): %.2f ms = %.2fx floor\n", t,
                bytes_ms, bytes_ms / floor_ms);
    for (StepRule rule : {StepRule::kAdaptive, StepRule::kLipschitz}) {
      const Timing tm = BestOf(*packed, k, t, rule, warmup, iters, runs);
      std::printf(
          "threads %d: Algorithm 1 (%s) %8.2f ms/iter (mean %.2f, cpu %.2f ms, %.2f passes/iter, "
          "fastest 1-pass iter %.2f), "
          "%.2fx floor, %.1fx faster than naive (C = %.6g after %d iters)\n",
          t, rule == StepRule::kAdaptive ? "adaptive " : "lipschitz", tm.ms_per_iter,
          tm.mean_ms_per_iter, tm.cpu_ms_per_iter, tm.passes_per_iter, tm.best_one_pass_ms,
          tm.ms_per_iter / floor_ms,
          naive / tm.ms_per_iter, tm.final_objective, tm.iterations);
      if (t == max_threads && rule == StepRule::kAdaptive) {
        floor_default = floor_ms;
        default_timing = tm;
      }
    }
  }
  // The headline: the default configuration (adaptive step rule) on all threads.
  const double ratio = default_timing.ms_per_iter / floor_default;
  std::printf(
      "\nRESULT (adaptive, %d threads): %.2f ms/iter (mean %.2f), floor %.2f ms, ratio %.2fx, "
      "naive %.2f ms, %.2f passes/iter; target <= 25 ms and <= 2x floor: %s\n",
      max_threads, default_timing.ms_per_iter, default_timing.mean_ms_per_iter, floor_default,
      ratio, naive, default_timing.passes_per_iter,
      default_timing.ms_per_iter <= 25 && ratio <= 2 ? "met" : "NOT met");
  return 0;
}
