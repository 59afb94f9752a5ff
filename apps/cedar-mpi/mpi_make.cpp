// make_hook.hpp across MPI ranks (linked into `cedar-mpi`; docs/mpi.md), window by window.
// make_chunked (a version-2 .cedar): rank 0 hands out units of consecutive chunks on request
// (each rank holds two; it gets the next when rank 0 has received one whole), every rank
// rasterises its units (ConvertOptions::chunk_filter) and compresses their chunks into their zstd
// frames, the ranks other than 0 send them (wire.hpp), and rank 0 appends each chunk in chunk
// order (native_detail::ChunkFileWriter) without ever holding the whole image: a rank slowed by
// other jobs takes fewer units instead of keeping the others waiting. convert_for_make (other
// formats): every rank rasterises the chunks k with k mod P = rank, the ranks other than 0 send
// rank 0 each chunk that differs from the surround, rank 0 installs them into its own image
// (Grid::set_chunk) and writes it with the normal writer. A chunk's content, and its version-2
// frame, depend only on its own cells, so the file is the one `cedar make` writes, for every P
// and whichever rank computed which chunk.

#include <algorithm>
#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/error.hpp"
#include "cedar/tir.hpp"
#include "core/index.hpp"
#include "core/value_range.hpp"
#include "io/native_chunks.hpp"
#include "make_hook.hpp"
#include "session.hpp"
#include "wire.hpp"

namespace cedar::cli {
namespace {

template <int n>
std::array<std::int64_t, 4> size_of(const Grid<n>& grid) {
  std::array<std::int64_t, 4> s{};
  for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(i)] = grid.size()[i];
  return s;
}

std::string size_text(const std::array<std::int64_t, 4>& s) {
  std::string t;
  for (const std::int64_t x : s) {
    if (x) t += (t.empty() ? "" : " x ") + std::to_string(x);
  }
  return t;
}

}  // namespace

template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant,
                                                 const ConvertOptions& options) {
  const int me = mpi::rank(), count = mpi::ranks();
  ConvertOptions mine = options;
  mine.chunk_filter = [me, count, all = options.chunk_filter](std::int64_t k) {
    return k % count == me && (!all || all(k));
  };
  Converted<Image> made = convert_image<Image, n>(shape, frame, quant, mine);
  Grid<n>& grid = made.image.grid;
  const std::int32_t fill = made.image.surround;

  if (me != 0) {
    mpi::ChunksDone done{0, made.stats, size_of<n>(grid), fill};
    const Index<n> chunks = grid.chunk_counts();
    for (std::int64_t k = me; k < grid.chunk_count(); k += count) {
      std::int32_t v;
      if (grid.chunk_uniform(detail::unlinear<n>(k, chunks), v) && v == fill) continue;
      mpi::post(0, mpi::kTagChunk, mpi::encode_chunk<n>(grid, k));
      ++done.chunks_sent;
    }
    mpi::post(0, mpi::kTagChunksDone, mpi::encode_chunks_done(done));
    mpi::flush();
    return std::nullopt;
  }

  std::int32_t m = 0;
  if constexpr (Image::kind == ImageKind::cdr) m = made.image.quant.m;
  const detail::ValueRange range = detail::range_of(Image::kind, m);
  const Index<n> chunks = grid.chunk_counts();
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(grid.chunk_count()), 0);
  std::string failure;  // the first problem; the other ranks' messages are still all received
  std::vector<std::byte> buffer;
  for (int source = 1; source < count; ++source) {
    const std::string from = "rank " + std::to_string(source) + ": ";
    std::int64_t received = 0;
    for (bool more = true; more;) {
      int tag = 0;
      const std::span<const std::byte> message = mpi::receive(source, tag, buffer);
      try {
        if (tag == mpi::kTagChunk) {
          if (!failure.empty()) continue;
          mpi::DecodedChunk<n> chunk = mpi::decode_chunk<n>(message, grid, fill, range);
          if (chunk.index % count != source) {
            throw Error("chunk message: chunk " + std::to_string(chunk.index) + " is rank " +
                        std::to_string(chunk.index % count) + "'s");
          }
          if (seen[static_cast<std::size_t>(chunk.index)]++) {
            throw Error("chunk message: chunk " + std::to_string(chunk.index) + " sent twice");
          }
          grid.set_chunk(detail::unlinear<n>(chunk.index, chunks), std::move(chunk.chunk));
          ++received;
        } else if (tag == mpi::kTagChunksDone) {
          more = false;
          const mpi::ChunksDone done = mpi::decode_chunks_done(message);
          if (done.size != size_of<n>(grid) || done.surround != fill) {
            throw Error("rasterised a " + size_text(done.size) + " image with surround " +
                        std::to_string(done.surround) + ", rank 0 a " +
                        size_text(size_of<n>(grid)) + " one with surround " + std::to_string(fill) +
                        " (do all ranks read the same scene?)");
          }
          if (failure.empty() && done.chunks_sent != received) {
            throw Error("chunks-done message: says " + std::to_string(done.chunks_sent) +
                        " chunks were sent, " + std::to_string(received) + " arrived");
          }
          made.stats += done.stats;
        } else if (tag == mpi::kTagEnd) {  // the rank's command ended before its chunks were sent
          more = false;
          throw Error(mpi::early_end(source, message));
        } else {
          throw Error("a message with the unknown tag " + std::to_string(tag));
        }
      } catch (const Error& e) {
        if (failure.empty()) failure = from + e.what();
      }
    }
  }
  if (!failure.empty()) throw mpi::RankFailed(failure);
  return made;
}

namespace {

/// Rank 0 refuses what another rank sent, or that rank failed: "rank r: <message>" once every
/// rank has been stopped and its messages received to their end (Dispatcher::stop_and_drain).
struct StreamFailure {
  int source;
  std::string message;
};

/// Decoders and checks of another rank's messages: a cedar::Error becomes that rank's failure.
template <class F>
auto from(int source, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    throw StreamFailure{source, e.what()};
  }
}

/// The header field that holds byte `at` of an identity (docs/format.md "Header").
std::string identity_field(std::size_t at) {
  static const std::pair<std::size_t, const char*> fields[] = {
      {10, "magic"}, {12, "version"},  {13, "kind"},  {14, "dimension"},
      {15, "bits"},  {16, "reserved"}, {24, "sigma"}, {56, "origin"},
      {88, "size"},  {92, "surround"}, {96, "m"},     {104, "gamma"}};
  for (const auto& [end, name] : fields) {
    if (at < end) return name;
  }
  return "?";
}

/// Chunks in a unit of work (docs/mpi.md "Chunk order: handed out"): about 16 units a rank in
/// each window, so that the last unit handed out keeps the other ranks waiting for at most a
/// sixteenth of a rank's share, and at least a batch of chunks. One rasterisation per unit costs
/// a grid of the whole frame's bookkeeping (16 bytes a chunk): 16 units a rank keep it a small
/// part of a window's work. Alone (P = 1) the window is one unit.
std::int64_t unit_chunks(std::int64_t window_chunks, int count, std::size_t batch) {
  if (count == 1) return std::max<std::int64_t>(window_chunks, 1);
  const std::int64_t units = 16 * static_cast<std::int64_t>(count);
  return std::max<std::int64_t>(static_cast<std::int64_t>(batch),
                                (window_chunks + units - 1) / units);
}

/// Units a rank holds at once (the one it computes and the next), so that it does not wait for
/// rank 0 — which answers between its own batches — to hand out its next one.
constexpr std::size_t kUnitsAhead = 2;

using Unit = std::pair<std::int64_t, std::int64_t>;  ///< chunks [first, end)
using Pending = std::map<std::int64_t, native_detail::EncodedChunk>;

/// Rank 0's side of a chunked make (docs/mpi.md "Protocol"): hands out the units of each window
/// in chunk order, on request — a rank gets its next unit when rank 0 has received the whole of
/// one it held — and receives the other ranks' messages as they arrive, keeping their compressed
/// chunks until rank 0 writes them in chunk order.
class Dispatcher {
 public:
  Dispatcher(int count, int n, int bits, std::uint64_t levels)
      : ranks_(static_cast<std::size_t>(count)), n_(n), bits_(bits), levels_(levels) {}

  /// Window [first, end) begins: every other rank gets its first units.
  void begin_window(std::int64_t first, std::int64_t end, std::int64_t unit) {
    first_ = first;
    end_ = end;
    unit_ = unit;
    next_unit_ = first;
    for (std::size_t r = 1; r < ranks_.size(); ++r) {
      for (std::size_t k = 0; k < kUnitsAhead; ++k) hand_out(static_cast<int>(r));
    }
  }

  /// The next unit not handed out yet (rank 0 computes it), if any.
  std::optional<Unit> take() {
    if (next_unit_ >= end_) return std::nullopt;
    const Unit u{next_unit_, std::min(end_, next_unit_ + unit_)};
    next_unit_ = u.second;
    return u;
  }

  /// Every rank's begin message, compared with rank 0's identity.
  void begins(const mpi::Identity& mine) {
    for (int source = 1; source < static_cast<int>(ranks_.size()); ++source) {
      const std::span<const std::byte> m = next(source, mpi::kTagBegin, "begin message");
      const mpi::Identity theirs = from(source, [&] { return mpi::decode_begin(m); });
      const auto differ = std::mismatch(mine.begin(), mine.end(), theirs.begin()).first;
      if (differ != mine.end()) {
        throw StreamFailure{source,
                            "rasterises another image than rank 0: header." +
                                identity_field(static_cast<std::size_t>(differ - mine.begin())) +
                                " differs (do all ranks read the same scene?)"};
      }
    }
  }

  /// Handles every message that has arrived, without waiting.
  void poll(Pending& pending) {
    for (int source = 1; source < static_cast<int>(ranks_.size()); ++source) {
      while (ranks_[static_cast<std::size_t>(source)].open && mpi::has_message(source))
        handle(source, pending);
    }
  }

  /// Waits for a message from some rank and handles it.
  void wait(Pending& pending) { handle(mpi::wait_for_any(), pending); }

  /// After the window's last chunk was written: tells every rank, and returns their window-done
  /// messages.
  std::vector<mpi::WindowDone> end_window() {
    for (int source = 1; source < static_cast<int>(ranks_.size()); ++source) {
      mpi::post(source, mpi::kTagAssign,
                mpi::encode_assign({mpi::Assign::Kind::window_over, first_, end_}));
    }
    std::vector<mpi::WindowDone> done;
    for (int source = 1; source < static_cast<int>(ranks_.size()); ++source) {
      const std::span<const std::byte> m = next(source, mpi::kTagWindowDone, "window-done message");
      const mpi::WindowDone d = from(source, [&] { return mpi::decode_window_done(m); });
      if (d.first != first_ || d.end != end_) {
        throw StreamFailure{source, "window-done message: window " + std::to_string(d.first) +
                                        ".." + std::to_string(d.end) + " where " +
                                        std::to_string(first_) + ".." + std::to_string(end_) +
                                        " was due"};
      }
      done.push_back(d);
    }
    return done;
  }

  /// Every rank's chunks-done message, with the number of chunks received from it.
  std::vector<std::pair<mpi::ChunksDone, std::int64_t>> chunks_done() {
    std::vector<std::pair<mpi::ChunksDone, std::int64_t>> all;
    for (int source = 1; source < static_cast<int>(ranks_.size()); ++source) {
      const std::span<const std::byte> m = next(source, mpi::kTagChunksDone, "chunks-done message");
      all.emplace_back(from(source, [&] { return mpi::decode_chunks_done(m); }),
                       ranks_[static_cast<std::size_t>(source)].received);
    }
    return all;
  }

  /// After a failure: tells every rank still sending to stop, and receives what it still sends
  /// up to its chunks-done or end message, so that no rank waits for rank 0.
  void stop_and_drain() {
    for (std::size_t r = 1; r < ranks_.size(); ++r) {
      if (ranks_[r].open)
        mpi::post(static_cast<int>(r), mpi::kTagAssign,
                  mpi::encode_assign({mpi::Assign::Kind::stop, 0, 0}));
    }
    for (std::size_t r = 1; r < ranks_.size(); ++r) {
      while (ranks_[r].open) {
        int tag = 0;
        const std::span<const std::byte> m = mpi::receive(static_cast<int>(r), tag, buffer_);
        if (tag == mpi::kTagChunksDone) ranks_[r].open = false;
        if (tag == mpi::kTagEnd) {
          ranks_[r].open = false;
          mpi::early_end(static_cast<int>(r), m);
        }
      }
    }
  }

 private:
  struct Rank {
    bool open = true;        ///< its chunks-done or end message not received yet
    std::deque<Unit> units;  ///< handed out, not received whole yet, oldest first
    std::int64_t next = 0;   ///< the chunk due next (in units.front())
    std::int64_t received = 0;
  };

  void hand_out(int source) {
    const std::optional<Unit> u = take();
    if (!u) return;
    Rank& s = ranks_[static_cast<std::size_t>(source)];
    if (s.units.empty()) s.next = u->first;
    s.units.push_back(*u);
    mpi::post(source, mpi::kTagAssign,
              mpi::encode_assign({mpi::Assign::Kind::unit, u->first, u->second}));
  }

  /// The next message of `source`, which must have tag `want` (`what` names it); the rank's end
  /// message in its place means it failed (or ran another command).
  std::span<const std::byte> next(int source, int want, const std::string& what) {
    int tag = 0;
    const std::span<const std::byte> m = mpi::receive(source, tag, buffer_);
    if (tag == want) {
      if (tag == mpi::kTagChunksDone) ranks_[static_cast<std::size_t>(source)].open = false;
      return m;
    }
    refuse(source, tag, m, what);
  }

  [[noreturn]] void refuse(int source, int tag, std::span<const std::byte> m,
                           const std::string& what) {
    Rank& s = ranks_[static_cast<std::size_t>(source)];
    if (tag == mpi::kTagEnd) {
      s.open = false;
      throw StreamFailure{source, mpi::early_end(source, m)};
    }
    if (tag == mpi::kTagChunksDone) s.open = false;
    throw StreamFailure{source, "sent a message with tag " + std::to_string(tag) + " where its " +
                                    what + " was due (do all ranks run the same command?)"};
  }

  /// One message of `source` within a window: its compressed chunks, each the one due next.
  void handle(int source, Pending& pending) {
    int tag = 0;
    const std::span<const std::byte> m = mpi::receive(source, tag, buffer_);
    if (tag != mpi::kTagFrames) refuse(source, tag, m, "frames message");
    std::vector<mpi::CompressedChunk> frames = from(source, [&] { return mpi::decode_frames(m); });
    Rank& s = ranks_[static_cast<std::size_t>(source)];
    for (mpi::CompressedChunk& f : frames) {
      if (s.units.empty() || f.chunk != s.next) {
        throw StreamFailure{source, "frames message: chunk " + std::to_string(f.chunk) + " where " +
                                        (s.units.empty() ? std::string("none")
                                                         : "chunk " + std::to_string(s.next)) +
                                        " was due"};
      }
      from(source, [&] { native_detail::check_encoded(f.encoded, f.chunk, n_, bits_, levels_); });
      pending.emplace(f.chunk, std::move(f.encoded));
      ++s.received;
      if (++s.next == s.units.front().second) {
        s.units.pop_front();
        if (!s.units.empty()) s.next = s.units.front().first;
        hand_out(source);  // the rank asks for more by finishing a unit
      }
    }
  }

  std::vector<Rank> ranks_;
  int n_, bits_;
  std::uint64_t levels_;
  std::int64_t first_ = 0, end_ = 0, unit_ = 1, next_unit_ = 0;
  std::vector<std::byte> buffer_;
};

}  // namespace

template <class Image, int n>
std::optional<ChunkedMake<Image>> make_chunked(const Shape<n>& shape, const Frame<n>& frame,
                                               const Quant& quant, const ConvertOptions& options,
                                               const std::string& output, std::int64_t window) {
  const int me = mpi::rank(), count = mpi::ranks();
  std::int64_t chunks = 1;
  for (int i = 0; i < n; ++i) chunks *= (frame.size[i] + kChunkSide - 1) / kChunkSide;
  window = std::max<std::int64_t>(window, 1);
  ConvertOptions o = options;
  o.exec.progress = nullptr;  // rank 0's progress counts windows
  // Chunks compressed at a time (in parallel, o.exec's threads) and sent in one message.
  const std::size_t batch = std::max<std::size_t>(
      16, 2 * static_cast<std::size_t>(std::max(1, o.exec.effective_threads())));
  // The chunks [first, end) (first == end: none, which gives the image's identity).
  const auto rasterise = [&](std::int64_t first, std::int64_t end) {
    o.chunk_filter = [first, end, all = options.chunk_filter](std::int64_t k) {
      return k >= first && k < end && (!all || all(k));
    };
    return convert_image<Image, n>(shape, frame, quant, o);
  };
  // Compresses the chunks of `unit` of `image`, a batch at a time, handing each batch to `out`.
  const auto encode_unit = [&](const Image& image, const Unit& unit, const auto& out) {
    std::vector<std::int64_t> ks;
    for (std::int64_t k = unit.first; k < unit.second; ++k) ks.push_back(k);
    for (std::size_t at = 0; at < ks.size(); at += batch) {
      const std::span<const std::int64_t> part =
          std::span(ks).subspan(at, std::min(batch, ks.size() - at));
      out(part, native_detail::encode_chunks(image, part, o.exec, output));
    }
  };
  // Every rank first rasterises no chunk at all: the image's identity, sent (or, on rank 0,
  // compared) before any work, and its empty grid's bookkeeping.
  const Converted<Image> model = rasterise(0, 0);
  const std::size_t empty_grid_bytes = model.image.grid.memory_bytes();

  if (me != 0) {  // compute the units rank 0 hands out, and send their compressed chunks
    mpi::post(0, mpi::kTagBegin,
              mpi::encode_begin(native_detail::identity_of(model.image, output)));
    mpi::ChunksDone done;
    done.size = size_of<n>(model.image.grid);
    done.surround = model.image.surround;
    std::vector<std::byte> buffer;
    bool stopped = false;
    for (std::int64_t first = 0; first < chunks && !stopped; first += window) {
      const std::int64_t end = std::min(chunks, first + window);
      std::size_t window_bytes = empty_grid_bytes;
      std::int64_t dense_tiles = 0;
      for (;;) {
        int tag = 0;
        const std::span<const std::byte> m = mpi::receive(0, tag, buffer);
        if (tag != mpi::kTagAssign) {
          throw Error("rank 0 sent a message with tag " + std::to_string(tag) +
                      " where an assign message was due");
        }
        const mpi::Assign a = mpi::decode_assign(m);
        if (a.kind == mpi::Assign::Kind::stop) {
          stopped = true;
          break;
        }
        if (a.kind == mpi::Assign::Kind::window_over) {
          if (a.first != first || a.end != end) {
            throw Error("assign message: window " + std::to_string(a.first) + ".." +
                        std::to_string(a.end) + " is over where " + std::to_string(first) + ".." +
                        std::to_string(end) + " is computed");
          }
          break;
        }
        if (a.first < first || a.end > end) {
          throw Error("assign message: unit " + std::to_string(a.first) + ".." +
                      std::to_string(a.end) + " outside the window " + std::to_string(first) +
                      ".." + std::to_string(end));
        }
        const Converted<Image> made = rasterise(a.first, a.end);
        encode_unit(made.image, Unit{a.first, a.end},
                    [&](std::span<const std::int64_t> part,
                        std::vector<native_detail::EncodedChunk> encoded) {
                      std::vector<mpi::CompressedChunk> frames(part.size());
                      for (std::size_t j = 0; j < part.size(); ++j)
                        frames[j] = {part[j], std::move(encoded[j])};
                      mpi::post(0, mpi::kTagFrames, mpi::encode_frames(frames));
                      done.chunks_sent += static_cast<std::int64_t>(part.size());
                    });
        window_bytes += made.image.grid.memory_bytes() - empty_grid_bytes;
        dense_tiles += made.image.grid.dense_tiles();
        done.stats += made.stats;
      }
      if (stopped) break;
      mpi::post(0, mpi::kTagWindowDone,
                mpi::encode_window_done(
                    {first, end, static_cast<std::int64_t>(window_bytes), dense_tiles}));
    }
    mpi::post(0, mpi::kTagChunksDone, mpi::encode_chunks_done(done));
    mpi::flush();
    return std::nullopt;
  }

  // Rank 0: hands out the units, computes some itself, and writes every chunk in chunk order.
  ChunkedMake<Image> r;
  r.model.frame = model.image.frame;
  r.model.surround = model.image.surround;
  std::int32_t m = 0;
  if constexpr (Image::kind == ImageKind::cdr) {
    r.model.quant = model.image.quant;
    m = model.image.quant.m;
  }
  const mpi::Identity mine = native_detail::identity_of(model.image, output);
  const detail::ValueRange range = detail::range_of(Image::kind, m);
  Dispatcher dispatcher(count, n, static_cast<int>(mine[14]),
                        static_cast<std::uint64_t>(range.hi - range.lo) + 1);
  std::unique_ptr<native_detail::ChunkFileWriter<Image>> writer;
  Pending pending;  // compressed chunks not written yet, by chunk number
  const auto write_ready = [&] {
    for (auto it = pending.begin(); it != pending.end() && it->first == writer->added();
         it = pending.erase(it))
      writer->add(it->second);
  };
  try {
    for (std::int64_t first = 0; first < chunks; first += window) {
      const std::int64_t end = std::min(chunks, first + window);
      dispatcher.begin_window(first, end, unit_chunks(end - first, count, batch));
      if (!writer) {
        dispatcher.begins(mine);
        writer = std::make_unique<native_detail::ChunkFileWriter<Image>>(output, model.image);
      }
      std::size_t window_bytes = empty_grid_bytes;
      while (writer->added() < end) {
        dispatcher.poll(pending);
        write_ready();
        if (writer->added() == end) break;
        const std::optional<Unit> unit = dispatcher.take();
        if (!unit) {  // every unit handed out: wait for the others' chunks
          dispatcher.wait(pending);
          write_ready();
          continue;
        }
        const Converted<Image> made = rasterise(unit->first, unit->second);
        encode_unit(made.image, *unit,
                    [&](std::span<const std::int64_t> part,
                        std::vector<native_detail::EncodedChunk> encoded) {
                      for (std::size_t j = 0; j < part.size(); ++j)
                        pending.emplace(part[j], std::move(encoded[j]));
                      dispatcher.poll(pending);  // between batches: the others get their units
                      write_ready();
                    });
        window_bytes += made.image.grid.memory_bytes() - empty_grid_bytes;
        r.dense_tiles += made.image.grid.dense_tiles();
        r.stats += made.stats;
      }
      for (const mpi::WindowDone& d : dispatcher.end_window()) {
        window_bytes += static_cast<std::size_t>(d.grid_bytes) - empty_grid_bytes;
        r.dense_tiles += d.dense_tiles;
      }
      r.largest_window_bytes = std::max(r.largest_window_bytes, window_bytes);
      ++r.windows;
      if (options.exec.progress)
        options.exec.progress(static_cast<double>(end) / static_cast<double>(chunks));
    }
    std::array<std::int64_t, 4> size{};
    for (int i = 0; i < n; ++i) size[static_cast<std::size_t>(i)] = frame.size[i];
    int source = 1;
    for (const auto& [done, received] : dispatcher.chunks_done()) {
      if (done.size != size || done.surround != r.model.surround) {
        throw StreamFailure{source, "rasterised a " + size_text(done.size) +
                                        " image with surround " + std::to_string(done.surround) +
                                        ", rank 0 a " + size_text(size) + " one with surround " +
                                        std::to_string(r.model.surround) +
                                        " (do all ranks read the same scene?)"};
      }
      if (done.chunks_sent != received) {
        throw StreamFailure{source, "chunks-done message: says " +
                                        std::to_string(done.chunks_sent) + " chunks were sent, " +
                                        std::to_string(received) + " arrived"};
      }
      r.stats += done.stats;
      ++source;
    }
    writer->finish();
  } catch (const StreamFailure& f) {
    writer.reset();  // removes the temporary file: no output
    dispatcher.stop_and_drain();
    throw mpi::RankFailed("rank " + std::to_string(f.source) + ": " + f.message);
  } catch (...) {  // rank 0's own failure: the other ranks wait for their next unit
    writer.reset();
    dispatcher.stop_and_drain();
    throw;
  }
  return r;
}

bool makes_native_by_chunks() {
  return true;
}

bool runs_unsplit_work() {
  return mpi::rank() == 0;
}

CEDAR_MAKE_HOOK_INSTANTIATIONS()

}  // namespace cedar::cli
