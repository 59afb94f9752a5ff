// make_hook.hpp across MPI ranks (linked into `cedar-mpi`; docs/mpi.md). Every rank rasterises
// the chunks k with k mod P = rank (ConvertOptions::chunk_filter), window by window.
// make_chunked (a version-2 .cedar): every rank compresses its own chunks into their zstd frames
// and the ranks other than 0 send them (wire.hpp); rank 0 appends each chunk in chunk order as it
// comes (native_detail::ChunkFileWriter) without ever holding the whole image. convert_for_make
// (other formats): the ranks other than 0 send rank 0 each chunk that differs from the surround,
// rank 0 installs them into its own image (Grid::set_chunk) and writes it with the normal writer.
// A chunk's content, and its version-2 frame, depend only on its own cells, so the file is the
// one `cedar make` writes, for every P.

#include <algorithm>
#include <array>
#include <memory>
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

/// A rank's end message that came where its chunks were due: recorded (it is the rank's last
/// message, so finish() must not wait for another), and what to report — the rank's own error, or
/// that it ended without sending its chunks.
std::string early_end(int source, std::span<const std::byte> message) {
  cli::Outcome end;
  try {
    end = mpi::decode_end(message);
  } catch (const Error& e) {
    end = {1, e.what(), ""};
  }
  mpi::end_received(source, end);
  if (end.status == 0)
    return "ended its command without sending its chunks (do all ranks run the same command?)";
  return end.error.empty() ? "failed (exit status " + std::to_string(end.status) + ")" : end.error;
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
          throw Error(early_end(source, message));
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
/// stream has been received to its end (Streams::drain).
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

/// Rank 0's side of the other ranks' message streams in a chunked make (docs/mpi.md
/// "Protocol"): each rank's messages are received in the order it sent them, when they are due.
class Streams {
 public:
  explicit Streams(int count)
      : open_(static_cast<std::size_t>(count), 1),
        queued_(static_cast<std::size_t>(count)),
        at_(static_cast<std::size_t>(count), 0),
        received_(static_cast<std::size_t>(count), 0) {}

  /// The next message of `source`, which must have tag `want` (`what` names it); the rank's end
  /// message in its place means it failed (or ran another command).
  std::span<const std::byte> next(int source, int want, const std::string& what) {
    int tag = 0;
    const std::span<const std::byte> m = mpi::receive(source, tag, buffer_);
    if (tag == want) {
      if (tag == mpi::kTagChunksDone) open_[static_cast<std::size_t>(source)] = 0;
      return m;
    }
    if (tag == mpi::kTagEnd) end(source, m);  // throws
    if (tag == mpi::kTagChunksDone) open_[static_cast<std::size_t>(source)] = 0;
    throw StreamFailure{source, "sent a message with tag " + std::to_string(tag) + " where its " +
                                    what + " was due (do all ranks run the same command?)"};
  }

  /// The next compressed chunk of `source`, which must be chunk k.
  native_detail::EncodedChunk frame(int source, std::int64_t k) {
    const auto s = static_cast<std::size_t>(source);
    std::vector<mpi::CompressedChunk>& q = queued_[s];
    if (at_[s] == q.size()) {
      const std::span<const std::byte> m = next(source, mpi::kTagFrames, "frames message");
      q = from(source, [&] { return mpi::decode_frames(m); });
      at_[s] = 0;
    }
    mpi::CompressedChunk& f = q[at_[s]++];
    if (f.chunk != k) {
      throw StreamFailure{source, "frames message: chunk " + std::to_string(f.chunk) +
                                      " where chunk " + std::to_string(k) + " was due"};
    }
    ++received_[s];
    return std::move(f.encoded);
  }
  std::int64_t received(int source) const { return received_[static_cast<std::size_t>(source)]; }

  /// After a failure: receives what every stream still holds, up to its chunks-done or end
  /// message, so that no rank waits for its messages to be delivered.
  void drain() {
    for (std::size_t r = 1; r < open_.size(); ++r) {
      while (open_[r]) {
        int tag = 0;
        const std::span<const std::byte> m = mpi::receive(static_cast<int>(r), tag, buffer_);
        if (tag == mpi::kTagChunksDone) open_[r] = 0;
        if (tag == mpi::kTagEnd) {
          try {
            end(static_cast<int>(r), m);
          } catch (const StreamFailure&) {
          }
        }
      }
    }
  }

 private:
  [[noreturn]] void end(int source, std::span<const std::byte> m) {
    open_[static_cast<std::size_t>(source)] = 0;
    throw StreamFailure{source, early_end(source, m)};
  }

  std::vector<char> open_;
  std::vector<std::vector<mpi::CompressedChunk>> queued_;
  std::vector<std::size_t> at_;
  std::vector<std::int64_t> received_;
  std::vector<std::byte> buffer_;
};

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

/// The chunks of [first, end) that rank `me` of `count` computes: k ≡ me (mod count).
std::vector<std::int64_t> own_chunks(std::int64_t first, std::int64_t end, int me, int count) {
  std::vector<std::int64_t> ks;
  for (std::int64_t k = first + ((me - first % count) % count + count) % count; k < end; k += count)
    ks.push_back(k);
  return ks;
}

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
  const auto rasterise = [&](std::int64_t first, std::int64_t end) {
    o.chunk_filter = [first, end, me, count, all = options.chunk_filter](std::int64_t k) {
      return k >= first && k < end && k % count == me && (!all || all(k));
    };
    return convert_image<Image, n>(shape, frame, quant, o);
  };

  if (me != 0) {  // compress this rank's chunks and send them, window by window
    mpi::ChunksDone done;
    for (std::int64_t first = 0; first < chunks; first += window) {
      const std::int64_t end = std::min(chunks, first + window);
      const Converted<Image> made = rasterise(first, end);
      if (first == 0)
        mpi::post(0, mpi::kTagBegin,
                  mpi::encode_begin(native_detail::identity_of(made.image, output)));
      const std::vector<std::int64_t> ks = own_chunks(first, end, me, count);
      for (std::size_t at = 0; at < ks.size(); at += batch) {
        const std::span<const std::int64_t> part =
            std::span(ks).subspan(at, std::min(batch, ks.size() - at));
        std::vector<native_detail::EncodedChunk> encoded =
            native_detail::encode_chunks(made.image, part, o.exec, output);
        std::vector<mpi::CompressedChunk> frames(part.size());
        for (std::size_t j = 0; j < part.size(); ++j) frames[j] = {part[j], std::move(encoded[j])};
        mpi::post(0, mpi::kTagFrames, mpi::encode_frames(frames));
        done.chunks_sent += static_cast<std::int64_t>(part.size());
      }
      mpi::post(0, mpi::kTagWindowDone,
                mpi::encode_window_done({first, end,
                                         static_cast<std::int64_t>(made.image.grid.memory_bytes()),
                                         made.image.grid.dense_tiles()}));
      done.stats += made.stats;
      if (end == chunks) {
        done.size = size_of<n>(made.image.grid);
        done.surround = made.image.surround;
      }
    }
    mpi::post(0, mpi::kTagChunksDone, mpi::encode_chunks_done(done));
    mpi::flush();
    return std::nullopt;
  }

  // Rank 0: its own chunks and the others' frames, written in chunk order as they come.
  ChunkedMake<Image> r;
  Streams streams(count);
  std::unique_ptr<native_detail::ChunkFileWriter<Image>> writer;
  try {
    std::size_t empty_grid_bytes = 0;  // what a grid holds before any chunk
    int bits = 0;
    std::uint64_t levels = 0;
    for (std::int64_t first = 0; first < chunks; first += window) {
      const std::int64_t end = std::min(chunks, first + window);
      const Converted<Image> made = rasterise(first, end);
      if (!writer) {
        const mpi::Identity mine = native_detail::identity_of(made.image, output);
        for (int source = 1; source < count; ++source) {
          const std::span<const std::byte> m =
              streams.next(source, mpi::kTagBegin, "begin message");
          const mpi::Identity theirs = from(source, [&] { return mpi::decode_begin(m); });
          const auto differ = std::mismatch(mine.begin(), mine.end(), theirs.begin()).first;
          if (differ != mine.end()) {
            throw StreamFailure{
                source, "rasterises another image than rank 0: header." +
                            identity_field(static_cast<std::size_t>(differ - mine.begin())) +
                            " differs (do all ranks read the same scene?)"};
          }
        }
        writer = std::make_unique<native_detail::ChunkFileWriter<Image>>(output, made.image);
        r.model.frame = made.image.frame;
        r.model.surround = made.image.surround;
        std::int32_t m = 0;
        if constexpr (Image::kind == ImageKind::cdr) {
          r.model.quant = made.image.quant;
          m = made.image.quant.m;
        }
        const detail::ValueRange range = detail::range_of(Image::kind, m);
        levels = static_cast<std::uint64_t>(range.hi - range.lo) + 1;
        bits = static_cast<int>(mine[14]);
        empty_grid_bytes =
            Grid<n>(made.image.grid.size(), made.image.grid.value_bytes(), made.image.surround)
                .memory_bytes();
      }
      const std::vector<std::int64_t> ks = own_chunks(first, end, 0, count);
      std::vector<native_detail::EncodedChunk> encoded;
      std::size_t next_own = 0, at = 0;
      for (std::int64_t k = first; k < end; ++k) {
        const int owner = static_cast<int>(k % count);
        if (owner == 0) {
          if (at == encoded.size()) {
            const std::span<const std::int64_t> part =
                std::span(ks).subspan(next_own, std::min(batch, ks.size() - next_own));
            encoded = native_detail::encode_chunks(made.image, part, o.exec, output);
            next_own += part.size();
            at = 0;
          }
          writer->add(encoded[at++]);
        } else {
          const native_detail::EncodedChunk c = streams.frame(owner, k);
          from(owner, [&] { native_detail::check_encoded(c, k, n, bits, levels); });
          writer->add(c);
        }
      }
      std::size_t window_bytes = made.image.grid.memory_bytes();
      r.dense_tiles += made.image.grid.dense_tiles();
      for (int source = 1; source < count; ++source) {
        const std::span<const std::byte> m =
            streams.next(source, mpi::kTagWindowDone, "window-done message");
        const mpi::WindowDone d = from(source, [&] { return mpi::decode_window_done(m); });
        if (d.first != first || d.end != end) {
          throw StreamFailure{source, "window-done message: window " + std::to_string(d.first) +
                                          ".." + std::to_string(d.end) + " where " +
                                          std::to_string(first) + ".." + std::to_string(end) +
                                          " was due"};
        }
        window_bytes += static_cast<std::size_t>(d.grid_bytes) - empty_grid_bytes;
        r.dense_tiles += d.dense_tiles;
      }
      r.largest_window_bytes = std::max(r.largest_window_bytes, window_bytes);
      r.stats += made.stats;
      ++r.windows;
      if (options.exec.progress)
        options.exec.progress(static_cast<double>(end) / static_cast<double>(chunks));
    }
    std::array<std::int64_t, 4> size{};
    for (int i = 0; i < n; ++i) size[static_cast<std::size_t>(i)] = frame.size[i];
    for (int source = 1; source < count; ++source) {
      const std::span<const std::byte> m =
          streams.next(source, mpi::kTagChunksDone, "chunks-done message");
      const mpi::ChunksDone done = from(source, [&] { return mpi::decode_chunks_done(m); });
      if (done.size != size || done.surround != r.model.surround) {
        throw StreamFailure{source, "rasterised a " + size_text(done.size) +
                                        " image with surround " + std::to_string(done.surround) +
                                        ", rank 0 a " + size_text(size) + " one with surround " +
                                        std::to_string(r.model.surround) +
                                        " (do all ranks read the same scene?)"};
      }
      if (done.chunks_sent != streams.received(source)) {
        throw StreamFailure{source, "chunks-done message: says " +
                                        std::to_string(done.chunks_sent) + " chunks were sent, " +
                                        std::to_string(streams.received(source)) + " arrived"};
      }
      r.stats += done.stats;
    }
    writer->finish();
  } catch (const StreamFailure& f) {
    writer.reset();  // removes the temporary file: no output
    streams.drain();
    throw mpi::RankFailed("rank " + std::to_string(f.source) + ": " + f.message);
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
