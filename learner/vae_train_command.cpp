// `navrl vae-train` (thesis §8.1): trains the VAE on `navrl dataset` files with a train/test
// split, shows a progress line, writes per-epoch losses (CSV + PNG), checkpoints (resume
// with --resume), the encoder blob for actors and a reconstruction grid PNG (input /
// IP-Basic target / reconstruction, like thesis figure 8.4).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>

#include "cli/app.h"
#include "data/depth_dataset.h"
#include "learner/vae_train_command.h"
#include "learner/vae_trainer.h"
#include "log/log_export.h"
#include "plot/plot.h"
#include "util/duration.h"
#include "util/sections.h"
#include "util/stop.h"

namespace navrl::learner {
namespace {

namespace fs = std::filesystem;

struct VaeTrainOptions {
  std::vector<std::string> data;
  std::string out_dir = "runs/vae";
  bool resume = false;
  int grid_images = 8;
};

// Every frame of the files, in memory as uint16 millimetres.
struct Frames {
  int width = 0, height = 0;
  double max_range_m = 10;
  std::vector<std::uint16_t> mm;
  std::size_t count() const { return mm.size() / (static_cast<std::size_t>(width) * height); }
  void fill(const std::vector<std::size_t>& idx, std::size_t first, std::size_t n,
            float* out) const {
    const std::size_t px = static_cast<std::size_t>(width) * height;
    const float scale = static_cast<float>(1.0 / (max_range_m * 1000.0));
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint16_t* src = mm.data() + idx[first + i] * px;
      for (std::size_t k = 0; k < px; ++k) out[i * px + k] = std::min(1.0f, src[k] * scale);
    }
  }
};

Frames load_frames(const std::vector<std::string>& files, std::int64_t max_memory_mb) {
  Frames f;
  std::uint64_t total = 0;
  std::vector<std::unique_ptr<data::DepthDatasetReader>> readers;
  for (const std::string& file : files) {
    readers.push_back(std::make_unique<data::DepthDatasetReader>(file));
    const auto& m = readers.back()->meta();
    if (f.width == 0) {
      f.width = m.width;
      f.height = m.height;
      f.max_range_m = m.max_range_m;
    } else if (m.max_range_m != f.max_range_m) {
      throw std::runtime_error("vae-train: '" + file + "' normalises depth by " +
                               std::to_string(m.max_range_m) + " m, expected " +
                               std::to_string(f.max_range_m) + " m like the first file");
    } else if (m.width != f.width || m.height != f.height) {
      throw std::runtime_error("vae-train: '" + file + "' has " + std::to_string(m.width) + "x" +
                               std::to_string(m.height) + " frames, expected " +
                               std::to_string(f.width) + "x" + std::to_string(f.height));
    }
    total += readers.back()->frames();
  }
  const std::uint64_t bytes = total * f.width * f.height * 2;
  if (bytes > static_cast<std::uint64_t>(max_memory_mb) << 20) {
    throw std::runtime_error("vae-train: " + std::to_string(total) + " frames need " +
                             std::to_string(bytes >> 20) + " MiB, more than vae.max_memory_mb = " +
                             std::to_string(max_memory_mb) + "; raise it or use fewer files");
  }
  f.mm.resize(total * f.width * f.height);
  std::size_t at = 0;
  for (auto& r : readers) {
    const std::uint64_t n = r->frames();
    if (n) r->read_mm_batch(0, n, f.mm.data() + at);
    at += n * f.width * f.height;
  }
  return f;
}

struct EpochRow {
  int epoch;
  double wall_s;
  VaeLossValues train, test;
  double images_per_s;
};

void write_curves(const fs::path& dir, const std::vector<EpochRow>& rows) {
  std::ofstream csv(dir / "losses.csv");
  csv << "epoch,wall_s,train_total,train_reconstruction,train_edge,train_kl,test_total,"
         "test_reconstruction,test_edge,test_kl,images_per_s\n";
  plot::Series train{"train", {}, {}}, test{"test", {}, {}};
  for (const EpochRow& r : rows) {
    csv << r.epoch << ',' << r.wall_s << ',' << r.train.total << ',' << r.train.reconstruction
        << ',' << r.train.edge << ',' << r.train.kl << ',' << r.test.total << ','
        << r.test.reconstruction << ',' << r.test.edge << ',' << r.test.kl << ',' << r.images_per_s
        << '\n';
    train.x.push_back(r.epoch);
    train.y.push_back(r.train.total);
    test.x.push_back(r.epoch);
    test.y.push_back(r.test.total);
  }
  plot::write_png((dir / "losses.png").string(),
                  plot::line_plot("VAE loss per image", "epoch", {train, test}, 800, 480, true));
}

std::vector<EpochRow> read_rows(const fs::path& csv_path) {
  std::vector<EpochRow> rows;
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    EpochRow r{};
    ls >> r.epoch >> r.wall_s >> r.train.total >> r.train.reconstruction >> r.train.edge >>
        r.train.kl >> r.test.total >> r.test.reconstruction >> r.test.edge >> r.test.kl >>
        r.images_per_s;
    if (ls) rows.push_back(r);
  }
  return rows;
}

VaeLossValues weighted_mean(const VaeLossValues& acc, const VaeLossValues& b) {
  VaeLossValues m = acc;
  const double n = acc.images + b.images;
  auto mix = [&](double x, double y) { return (x * acc.images + y * b.images) / n; };
  m.total = mix(acc.total, b.total);
  m.reconstruction = mix(acc.reconstruction, b.reconstruction);
  m.edge = mix(acc.edge, b.edge);
  m.kl = mix(acc.kl, b.kl);
  m.images = static_cast<int>(n);
  return m;
}

int run_vae_train(const Config& cfg, const VaeTrainOptions& o) {
  if (o.data.empty()) {
    throw std::runtime_error("vae-train: give at least one --data FILE.h5 (or a .db3 log)");
  }
  const fs::path dir(o.out_dir);
  fs::create_directories(dir);
  save_config(cfg, (dir / "config.yaml").string());
  // Experience logs (navrl record) contribute their depth frames through an HDF5 copy.
  std::vector<std::string> data;
  for (const std::string& path : o.data) {
    if (fs::path(path).extension() != ".db3") {
      data.push_back(path);
      continue;
    }
    const std::string h5 = (dir / ("frames_of_" + fs::path(path).stem().string() + ".h5")).string();
    fs::remove(h5);
    const std::uint64_t n = log::export_depth_frames(path, h5, {});
    std::cerr << "vae-train: " << n << " depth frames from the experience log " << path << "\n";
    data.push_back(h5);
  }
  const Frames frames = load_frames(data, cfg.vae.max_memory_mb);
  const std::size_t n = frames.count();
  if (n < 2)
    throw std::runtime_error("vae-train: the data holds " + std::to_string(n) +
                             " frames; need at least 2");

  // Deterministic split by blocks of 16 consecutive frames: `navrl dataset` writes each frame
  // next to its flip, and neighbours are 0.2 s apart, so a per-frame split would leak near
  // copies of test images into training.
  constexpr std::size_t kBlock = 16;
  std::vector<std::size_t> blocks((n + kBlock - 1) / kBlock);
  std::iota(blocks.begin(), blocks.end(), 0);
  std::mt19937_64 rng(static_cast<std::uint64_t>(cfg.run.seed));
  std::shuffle(blocks.begin(), blocks.end(), rng);
  const std::size_t n_test_blocks = std::max<std::size_t>(
      1, static_cast<std::size_t>(cfg.vae.test_fraction * static_cast<double>(blocks.size())));
  std::vector<std::size_t> test, train;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    for (std::size_t i = blocks[k] * kBlock; i < std::min(n, (blocks[k] + 1) * kBlock); ++i) {
      (k < n_test_blocks ? test : train).push_back(i);
    }
  }
  if (train.empty()) throw std::runtime_error("vae-train: too few frames for a train/test split");
  std::cerr << "vae-train: " << n << " frames of " << frames.width << "x" << frames.height << " ("
            << train.size() << " train, " << test.size() << " test), loss "
            << cfg.vae.reconstruction << (cfg.vae.depth_weighted ? " depth-weighted" : "")
            << (cfg.vae.edge ? " + edge" : "") << " + KL\n";

  VaeTrainer::set_threads(cfg.vae.threads);
  VaeTrainer trainer(frames.height, frames.width, cfg.vae, static_cast<std::uint64_t>(cfg.run.seed),
                     frames.max_range_m);
  std::cerr << "vae-train: " << trainer.precision() << " training steps (vae.precision "
            << cfg.vae.precision << ")\n";
  if (configure_denoising(trainer, cfg, frames.max_range_m,
                          static_cast<std::uint64_t>(cfg.run.seed) ^ 0xD15EA5EULL)) {
    std::cerr << "vae-train: denoising: inputs through sim.depth_noise=" << cfg.sim.depth_noise
              << ", targets IP-Basic of the clean frames\n";
  }
  std::vector<EpochRow> rows;
  const fs::path ck_path = dir / "vae_checkpoint.bin";
  if (o.resume) {
    if (!fs::exists(ck_path))
      throw std::runtime_error("vae-train --resume: no checkpoint '" + ck_path.string() + "'");
    trainer.restore(read_file(ck_path.string()));
    rows = read_rows(dir / "losses.csv");
    std::cerr << "vae-train: resumed at epoch " << rows.size() << " (" << trainer.steps()
              << " steps)\n";
  }

  const std::size_t px = static_cast<std::size_t>(frames.width) * frames.height;
  const std::size_t bs = static_cast<std::size_t>(cfg.vae.batch_size);
  std::vector<float> batch(bs * px);
  const double wall0 = rows.empty() ? 0.0 : rows.back().wall_s;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t batches = std::max<std::size_t>(1, train.size() / bs);
  for (int epoch = static_cast<int>(rows.size()) + 1; epoch <= cfg.vae.epochs && !stop_requested();
       ++epoch) {
    std::mt19937_64 epoch_rng(static_cast<std::uint64_t>(cfg.run.seed) * 7919 + epoch);
    std::shuffle(train.begin(), train.end(), epoch_rng);
    VaeLossValues acc;
    const auto t_epoch = std::chrono::steady_clock::now();
    auto last_line = t_epoch;
    for (std::size_t b = 0; b < batches && !stop_requested(); ++b) {
      const std::size_t m = std::min(bs, train.size() - b * bs);
      frames.fill(train, b * bs, m, batch.data());
      acc = weighted_mean(acc, trainer.train_step(batch.data(), static_cast<int>(m)));
      const auto now = std::chrono::steady_clock::now();
      if (now - last_line > std::chrono::seconds(2) || b + 1 == batches) {
        const double s = std::chrono::duration<double>(now - t_epoch).count();
        const double ips = acc.images / s;
        const double left =
            ((batches - b - 1) * bs + (cfg.vae.epochs - epoch) * train.size()) / ips;
        std::cerr << "\rvae-train: epoch " << epoch << "/" << cfg.vae.epochs << " batch " << b + 1
                  << "/" << batches << " loss " << std::fixed << std::setprecision(1) << acc.total
                  << " (rec " << acc.reconstruction << " edge " << acc.edge << " kl " << acc.kl
                  << ") " << std::setprecision(0) << ips << " img/s ETA " << format_duration(left)
                  << "    " << std::flush;
        last_line = now;
      }
    }
    if (stop_requested()) {
      // An interrupted epoch is not recorded: --resume repeats it from the last checkpoint.
      std::cerr << "\nvae-train: interrupted in epoch " << epoch << "; the last checkpoint is "
                << "from epoch " << rows.size() << " (resume with --resume)\n";
      return 130;
    }
    const double train_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_epoch).count();
    VaeLossValues test_acc;
    for (std::size_t b = 0; b < test.size(); b += bs) {
      const std::size_t m = std::min(bs, test.size() - b);
      frames.fill(test, b, m, batch.data());
      test_acc = weighted_mean(test_acc, trainer.evaluate(batch.data(), static_cast<int>(m)));
    }
    const double wall =
        wall0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rows.push_back(EpochRow{epoch, wall, acc, test_acc, acc.images / train_s});
    std::cerr << "\nvae-train: epoch " << epoch << " train " << std::setprecision(1) << acc.total
              << " test " << test_acc.total << "\n";
    write_file_atomic(ck_path.string(), trainer.checkpoint());
    write_file_atomic((dir / "vae_encoder.blob").string(), trainer.encoder_blob());
    write_curves(dir, rows);
  }

  // The parameters alone: what `navrl learner` loads (learner.vae) and deploy/models holds.
  write_file_atomic((dir / "vae_model.blob").string(), trainer.model_blob());

  // Reconstruction grid of test images: input / IP-Basic target / reconstruction.
  const std::size_t g = std::min<std::size_t>(static_cast<std::size_t>(o.grid_images), test.size());
  std::vector<float> input(g * px), filtered(g * px), recon(g * px);
  frames.fill(test, 0, g, input.data());
  trainer.reconstruct(input.data(), static_cast<int>(g), filtered.data(), recon.data());
  std::vector<std::vector<cv::Mat>> grid_rows(3);
  for (std::size_t i = 0; i < g; ++i) {
    grid_rows[0].push_back(
        plot::colorize_depth(input.data() + i * px, frames.width, frames.height));
    grid_rows[1].push_back(
        plot::colorize_depth(filtered.data() + i * px, frames.width, frames.height));
    grid_rows[2].push_back(
        plot::colorize_depth(recon.data() + i * px, frames.width, frames.height));
  }
  plot::write_png((dir / "reconstructions.png").string(),
                  plot::grid(grid_rows, {"input", "IP-Basic", "VAE"}));
  std::cout << "vae-train: " << rows.size() << " epochs; outputs in " << dir.string()
            << " (losses.csv/png, reconstructions.png, vae_checkpoint.bin, vae_model.blob, "
               "vae_encoder.blob)\n";
  return 0;
}

}  // namespace

void register_vae_train_command(cli::CommandRegistry& registry) {
  auto o = std::make_shared<VaeTrainOptions>();
  CLI::App& cmd =
      registry.add(nullptr, "vae-train", "train and evaluate the depth VAE on dataset files",
                   [o](const Config& cfg) { return run_vae_train(cfg, *o); });
  cmd.add_option("--data", o->data,
                 "HDF5 file(s) from 'navrl dataset', or experience logs (.db3) from 'navrl record'")
      ->check(CLI::ExistingFile);
  cmd.add_option("--output-dir,-o", o->out_dir, "where checkpoints, curves and PNGs go");
  cmd.add_flag("--resume", o->resume, "continue from the checkpoint in the output directory");
  cmd.add_option("--grid-images", o->grid_images, "test images in the reconstruction PNG")
      ->check(CLI::Range(1, 64));
}

}  // namespace navrl::learner
