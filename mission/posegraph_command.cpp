#include "mission/posegraph_command.hpp"

#include <cstdio>
#include <fstream>
#include <optional>
#include <cstdint>

#include "estimation/slam/pose_graph.hpp"
#include "estimation/slam/pose_graph_io.hpp"
#include "mission/args.hpp"
#include "mission/cli.hpp"

namespace forager::mission {

namespace est = forager::estimation;

namespace {

// A pose graph of this size is far beyond any data set or mission; refusing
// it keeps a stray path (a disk image, /dev/zero) from exhausting memory.
constexpr std::uintmax_t kMaxFileBytes = 512u << 20;

enum class InitMode { kAuto, kOdometry, kFile };

int Usage(const std::string& problem) {
    std::fprintf(stderr, "forager posegraph: %s\n\nusage: forager posegraph IN [options]\n%s",
                 problem.c_str(), PoseGraphHelp().c_str());
    return kExitUsage;
}

std::optional<std::string> ReadFile(const std::string& path, std::string* error) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        *error = "cannot open " + path;
        return std::nullopt;
    }
    std::string text;
    char buffer[1 << 16];
    while (in) {
        in.read(buffer, sizeof buffer);
        text.append(buffer, static_cast<std::size_t>(in.gcount()));
        if (text.size() > kMaxFileBytes) {
            *error = path + " is larger than " + std::to_string(kMaxFileBytes >> 20) + " MiB";
            return std::nullopt;
        }
    }
    if (in.bad()) {
        *error = "read error on " + path;
        return std::nullopt;
    }
    return text;
}

bool WriteFile(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    return static_cast<bool>(out);
}

// Every vertex an edge names has an estimate of its own.
bool EdgesHaveVertices(const est::PoseGraph& graph) {
    for (const auto& e : graph.edges()) {
        if (!graph.HasVertex(e.from) || !graph.HasVertex(e.to)) return false;
    }
    return true;
}

}  // namespace

std::string PoseGraphHelp() {
    return "Reads a 2-D pose graph (g2o VERTEX_SE2 / EDGE_SE2 / FIX or TORO VERTEX2 / EDGE2,\n"
           "mixed freely; malformed lines are reported with their numbers and skipped),\n"
           "optimises it (Levenberg-Marquardt, sparse Cholesky) and prints vertices, edges,\n"
           "skipped lines, initial and final chi-square (sum of e' * Omega * e over all edges,\n"
           "as g2o reports it, without the robust kernel), iterations and seconds. The lowest\n"
           "fixed vertex (FIX), else the lowest id, is held constant.\n"
           "options:\n"
           "  -o, --out FILE          write the optimised graph as g2o text\n"
           "  --tum FILE              write the optimised vertices as a TUM trajectory\n"
           "                          (timestamp = vertex id)\n"
           "  --iterations N          solver iteration limit, 0..100000 (default 100)\n"
           "  --robust-width W        robust loss width on the whitened residual, sqrt of\n"
           "                          chi-square units; 0 = plain least squares (default 0)\n"
           "  --init MODE             initial estimates: odometry = chain the edges from the\n"
           "                          root vertex (odometry edges first, loop closures only\n"
           "                          where odometry does not reach), ignoring the file's\n"
           "                          vertex estimates; file = the file's estimates; auto =\n"
           "                          file when every vertex an edge names has an estimate,\n"
           "                          otherwise odometry (default auto)\n"
           "  --robust-loss L         huber or cauchy: the kernel --robust-width sets\n"
           "                          (default huber)\n"
           "  --threads N             solver threads, 1..64 (default 1)\n";
}

int PoseGraphCommand(const std::vector<std::string>& argv) {
    std::string in_path;
    std::optional<std::string> out_path;
    std::optional<std::string> tum_path;
    est::PoseGraphOptions options;
    InitMode init = InitMode::kAuto;
    try {
        // The shared parser knows long options only; -o is this command's one short option.
        std::vector<std::string> words;
        for (const auto& a : argv) words.push_back(a == "-o" ? "--out" : a);
        const Args args(words, {},
                        {"out", "tum", "iterations", "robust-width", "robust-loss", "init", "threads"});
        if (args.positional().empty()) return Usage("missing the pose-graph file");
        if (args.positional().size() > 1) {
            return Usage("unexpected argument '" + args.positional()[1] + "'");
        }
        in_path = args.positional().front();
        out_path = args.Value("out");
        tum_path = args.Value("tum");
        options.max_iterations = static_cast<int>(args.Integer("iterations", 0, 100000).value_or(100));
        options.robust_loss_width = args.Number("robust-width", 0.0, 1e9).value_or(0.0);
        options.threads = static_cast<int>(args.Integer("threads", 1, 64).value_or(1));
        if (const auto loss = args.Value("robust-loss")) {
            if (*loss == "cauchy") {
                options.robust_loss = est::RobustLoss::kCauchy;
            } else if (*loss != "huber") {
                return Usage("option '--robust-loss': '" + *loss + "' is not huber or cauchy");
            }
        }
        if (const auto mode = args.Value("init")) {
            if (*mode == "odometry") {
                init = InitMode::kOdometry;
            } else if (*mode == "file") {
                init = InitMode::kFile;
            } else if (*mode != "auto") {
                return Usage("option '--init': '" + *mode + "' is not odometry, file or auto");
            }
        }
    } catch (const UsageError& e) {
        return Usage(e.what());
    }

    std::string error;
    const std::optional<std::string> text = ReadFile(in_path, &error);
    if (!text) {
        std::fprintf(stderr, "forager posegraph: %s\n", error.c_str());
        return kExitFailure;
    }
    est::PoseGraph graph;
    const est::PoseGraphParseReport parsed = est::ParsePoseGraph(*text, &graph);
    for (const auto& p : parsed.problems) {
        std::fprintf(stderr, "%s:%zu: skipped: %s\n", in_path.c_str(), p.line, p.reason.c_str());
    }
    if (parsed.malformed_lines > parsed.problems.size()) {
        std::fprintf(stderr, "%s: %zu more malformed lines skipped\n", in_path.c_str(),
                     parsed.malformed_lines - parsed.problems.size());
    }

    std::printf("file: %s\n", in_path.c_str());
    std::printf("lines: %zu (vertex %zu, edge %zu, fixed %zu)\n", parsed.lines, parsed.vertices,
                parsed.edges, parsed.fixed);
    std::string unknown;
    for (const auto& tag : parsed.unknown_tags) unknown += (unknown.empty() ? "" : " ") + tag;
    std::printf("skipped lines: %zu (malformed %zu, unknown tag %zu%s%s)\n",
                parsed.malformed_lines + parsed.unknown_tag_lines, parsed.malformed_lines,
                parsed.unknown_tag_lines, unknown.empty() ? "" : ": ", unknown.c_str());

    const bool chain = init == InitMode::kOdometry ||
                       (init == InitMode::kAuto && !EdgesHaveVertices(graph));
    if (chain) {
        const est::ChainInitReport r = est::InitializeFromOdometry(&graph);
        std::printf("initialisation: odometry (root %lld, %zu chained, %zu unreachable)\n",
                    static_cast<long long>(r.root), r.initialised, r.unreachable);
    } else {
        std::printf("initialisation: file estimates\n");
    }
    std::printf("vertices: %zu\nedges: %zu\n", graph.vertices().size(), graph.edges().size());

    const est::PoseGraphSummary summary = graph.Optimize(options);
    if (!summary.solved) {
        std::fprintf(stderr, "forager posegraph: %s: %s\n", in_path.c_str(),
                     summary.message.c_str());
        return kExitFailure;
    }
    std::printf("chi2 initial: %.6f\nchi2 final: %.6f\n", summary.chi2_initial,
                summary.chi2_final);
    std::printf("iterations: %d%s\nseconds: %.6f\n", summary.iterations,
                summary.converged ? " (converged)" : " (not converged)", summary.seconds);
    std::printf("solver: %s\n", summary.message.c_str());

    if (out_path) {
        if (!WriteFile(*out_path, est::FormatG2o(graph))) {
            std::fprintf(stderr, "forager posegraph: cannot write %s\n", out_path->c_str());
            return kExitFailure;
        }
        std::printf("wrote %s\n", out_path->c_str());
    }
    if (tum_path) {
        if (!WriteFile(*tum_path,
                       est::FormatTumTrajectory(est::VerticesAsTrajectory(graph)))) {
            std::fprintf(stderr, "forager posegraph: cannot write %s\n", tum_path->c_str());
            return kExitFailure;
        }
        std::printf("wrote %s\n", tum_path->c_str());
    }
    return kExitOk;
}

}  // namespace forager::mission
