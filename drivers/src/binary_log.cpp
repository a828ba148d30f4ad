#include "ahrs/drivers/binary_log.hpp"

#include <fcntl.h>
#include <libdeflate.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <new>

#include <spdlog/spdlog.h>

#include "ahrs/core/error.hpp"

namespace ahrs::drivers {
namespace {

static_assert(std::endian::native == std::endian::little, "the binary log is little endian");
static_assert(sizeof(ImuSample) == kBinaryLogRecordBytes, "ImuSample layout changed");

constexpr char kBlockMagic[4] = {'B', 'L', 'K', '1'};
constexpr std::uint32_t kMaxRecordsPerBlock = 1u << 16;

// zlib's CRC-32 (the same values), computed by libdeflate: carry-less multiplication (PCLMUL /
// VPCLMUL) where the CPU has it, several times faster than zlib 1.2's table-driven crc32.
std::uint32_t crc32_of(const unsigned char* p, std::size_t n) {
  return libdeflate_crc32(0, p, n);
}

// Read chunk: large reads keep the system-call and copy overhead per sample negligible.
constexpr std::size_t kChunkBytes = std::size_t{8} << 20;

// The record layout (header comment) is ImuSample's own layout, field for field without padding,
// so a record is encoded and decoded by copying its 128 bytes.
static_assert(std::is_standard_layout_v<ImuSample> && std::is_trivially_copyable_v<ImuSample>);
static_assert(alignof(ImuSample) <= __STDCPP_DEFAULT_NEW_ALIGNMENT__ &&
              kBinaryLogHeaderBytes % 32 == 0 && kBinaryLogBlockHeaderBytes % 32 == 0 &&
              kBinaryLogRecordBytes % 32 == 0);
static_assert(offsetof(ImuSample, t_ns) == 0 && offsetof(ImuSample, gyro_rad_s) == 8 &&
              offsetof(ImuSample, accel_m_s2) == 32 && offsetof(ImuSample, mag_uT) == 56 &&
              offsetof(ImuSample, temperature_c) == 80 && offsetof(ImuSample, truth_q_wxyz) == 88 &&
              offsetof(ImuSample, flags) == 120 && offsetof(ImuSample, seq) == 124);

template <class T>
void put(unsigned char*& p, const T& v) {
  std::memcpy(p, &v, sizeof(T));
  p += sizeof(T);
}
template <class T>
T get(const unsigned char*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

void encode(const ImuSample& s, unsigned char* p) {
  std::memcpy(p, &s, kBinaryLogRecordBytes);
}

}  // namespace

bool is_binary_log(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[8];
  const bool ok = std::fread(magic, 1, 8, f) == 8 && std::memcmp(magic, kBinaryLogMagic, 8) == 0;
  std::fclose(f);
  return ok;
}

// ---- writer ----

BinaryLogWriter::BinaryLogWriter(const std::string& path, std::uint32_t records_per_block)
    : path_(path), per_block_(records_per_block) {
  if (per_block_ == 0 || per_block_ > kMaxRecordsPerBlock)
    throw Error(path + ": records_per_block must be 1.." + std::to_string(kMaxRecordsPerBlock));
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  block_.resize(kBinaryLogBlockHeaderBytes + std::size_t{per_block_} * kBinaryLogRecordBytes);
  unsigned char h[kBinaryLogHeaderBytes] = {};
  unsigned char* p = h;
  std::memcpy(p, kBinaryLogMagic, 8);
  p += 8;
  put(p, kBinaryLogVersion);
  put(p, static_cast<std::uint32_t>(kBinaryLogHeaderBytes));
  put(p, static_cast<std::uint32_t>(kBinaryLogRecordBytes));
  put(p, per_block_);
  put(p, system_now_ns());
  const std::uint32_t crc = crc32_of(h, kBinaryLogHeaderBytes - 4);
  std::memcpy(h + kBinaryLogHeaderBytes - 4, &crc, 4);
  if (std::fwrite(h, 1, sizeof h, f_) != sizeof h || std::fflush(f_) != 0) {
    std::fclose(f_);
    throw Error(path + ": write failed (" + std::strerror(errno) + ")");
  }
}

BinaryLogWriter::~BinaryLogWriter() {
  try {
    flush();
  } catch (const Error& e) {
    spdlog::error("{}", e.what());
  }
  std::fclose(f_);
}

void BinaryLogWriter::write(const ImuSample& s) {
  if (in_block_ == 0) first_t_ns_ = s.t_ns;
  encode(s, block_.data() + kBinaryLogBlockHeaderBytes +
                std::size_t{in_block_} * kBinaryLogRecordBytes);
  ++records_;
  if (++in_block_ == per_block_) write_block();
}

void BinaryLogWriter::write_block() {
  if (in_block_ == 0) return;
  const std::size_t payload = std::size_t{in_block_} * kBinaryLogRecordBytes;
  unsigned char* p = block_.data();
  std::memcpy(p, kBlockMagic, 4);
  p += 4;
  put(p, in_block_);
  put(p, block_index_);
  put(p, first_t_ns_);
  put(p, crc32_of(block_.data() + kBinaryLogBlockHeaderBytes, payload));
  put(p, crc32_of(block_.data(), kBinaryLogBlockHeaderBytes - 4));
  const std::size_t n = kBinaryLogBlockHeaderBytes + payload;
  // The whole block in one write and straight to the OS: a crash after this loses nothing of it.
  if (std::fwrite(block_.data(), 1, n, f_) != n || std::fflush(f_) != 0)
    throw Error(path_ + ": write failed (" + std::strerror(errno) + ")");
  ++block_index_;
  in_block_ = 0;
}

void BinaryLogWriter::flush() {
  write_block();
  if (std::fflush(f_) != 0) throw Error(path_ + ": write failed (" + std::strerror(errno) + ")");
}

void BinaryLogWriter::sync() {
  flush();
  if (::fsync(fileno(f_)) != 0)
    throw Error(path_ + ": fsync failed (" + std::strerror(errno) + ")");
}

// ---- reader ----

BinaryLogReader::BinaryLogReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
  const auto fail = [&](const std::string& why) {
    ::close(fd_);
    fd_ = -1;
    throw Error(path + ": " + why);
  };
  ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  chunk_size_ = kChunkBytes;
  chunk_ = std::make_unique<unsigned char[]>(chunk_size_);
  if (fill(kBinaryLogHeaderBytes) < kBinaryLogHeaderBytes) fail("binary log header is truncated");
  const unsigned char* h = chunk_.get();
  if (std::memcmp(h, kBinaryLogMagic, 8) != 0) fail("not a binary AHRS log (bad magic)");
  const unsigned char* p = h + 8;
  const auto version = get<std::uint32_t>(p);
  const auto header_bytes = get<std::uint32_t>(p);
  const auto record_bytes = get<std::uint32_t>(p);
  per_block_ = get<std::uint32_t>(p);
  std::uint32_t crc;
  std::memcpy(&crc, h + kBinaryLogHeaderBytes - 4, 4);
  if (crc != crc32_of(h, kBinaryLogHeaderBytes - 4)) fail("binary log header CRC mismatch");
  if (version != kBinaryLogVersion)
    fail("binary log version " + std::to_string(version) +
         " is not supported (this reader: " + std::to_string(kBinaryLogVersion) + ")");
  if (header_bytes != kBinaryLogHeaderBytes || record_bytes != kBinaryLogRecordBytes ||
      per_block_ == 0 || per_block_ > kMaxRecordsPerBlock)
    fail("binary log header has unsupported sizes");
  // A chunk always holds at least one whole block.
  const std::size_t block_bytes =
      kBinaryLogBlockHeaderBytes + std::size_t{per_block_} * kBinaryLogRecordBytes;
  if (2 * block_bytes > chunk_size_) {
    auto bigger = std::make_unique<unsigned char[]>(2 * block_bytes);
    std::memcpy(bigger.get(), chunk_.get(), chunk_end_);
    chunk_ = std::move(bigger);
    chunk_size_ = 2 * block_bytes;
  }
  chunk_pos_ = kBinaryLogHeaderBytes;
  offset_ = kBinaryLogHeaderBytes;
}

BinaryLogReader::~BinaryLogReader() {
  if (fd_ >= 0) ::close(fd_);
}

// Makes `want` bytes available at chunk_pos_ if the file has them; returns how many are.
std::size_t BinaryLogReader::fill(std::size_t want) {
  if (chunk_end_ - chunk_pos_ >= want || eof_) return chunk_end_ - chunk_pos_;
  // Keep the unread rest at the start of the chunk, then read as much as fits.
  const std::size_t rest = chunk_end_ - chunk_pos_;
  if (chunk_pos_ > 0) std::memmove(chunk_.get(), chunk_.get() + chunk_pos_, rest);
  chunk_pos_ = 0;
  chunk_end_ = rest;
  while (chunk_end_ < want && !eof_) {
    const ssize_t got = ::read(fd_, chunk_.get() + chunk_end_, chunk_size_ - chunk_end_);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw Error(path_ + ": read failed at byte " + std::to_string(offset_ + chunk_end_) + " (" +
                  std::strerror(errno) + ")");
    }
    if (got == 0) eof_ = true;
    chunk_end_ += static_cast<std::size_t>(got);
  }
  return chunk_end_;
}

void BinaryLogReader::set_tail(BinaryTail tail, const std::string& why) {
  tail_ = tail;
  tail_message_ = path_ + ": " + why + " in block " + std::to_string(block_index_) + " at byte " +
                  std::to_string(offset_) + "; kept " + std::to_string(position_) +
                  " samples before it";
  spdlog::warn("{}", tail_message_);
  done_ = true;
}

bool BinaryLogReader::load_block() {
  const std::size_t got = fill(kBinaryLogBlockHeaderBytes);
  if (got == 0) {
    done_ = true;  // clean end of file
    return false;
  }
  if (got < kBinaryLogBlockHeaderBytes) {
    set_tail(BinaryTail::kTruncated, "truncated block header");
    return false;
  }
  const unsigned char* h = chunk_.get() + chunk_pos_;
  const unsigned char* p = h;
  std::uint32_t header_crc;
  std::memcpy(&header_crc, h + kBinaryLogBlockHeaderBytes - 4, 4);
  if (std::memcmp(h, kBlockMagic, 4) != 0 ||
      header_crc != crc32_of(h, kBinaryLogBlockHeaderBytes - 4)) {
    set_tail(BinaryTail::kCorrupt, "corrupt block header");
    return false;
  }
  p += 4;
  const auto count = get<std::uint32_t>(p);
  const auto index = get<std::uint64_t>(p);
  p += 8;  // first_t_ns: for tools that seek; the records carry their own times
  const auto payload_crc = get<std::uint32_t>(p);
  if (count == 0 || count > per_block_ || index != block_index_) {
    set_tail(BinaryTail::kCorrupt, "block header out of sequence");
    return false;
  }
  const std::size_t n = std::size_t{count} * kBinaryLogRecordBytes;
  if (fill(kBinaryLogBlockHeaderBytes + n) < kBinaryLogBlockHeaderBytes + n) {
    bad_records_ += count;
    set_tail(BinaryTail::kTruncated, "truncated block (" + std::to_string(count) + " records)");
    return false;
  }
  const unsigned char* payload = chunk_.get() + chunk_pos_ + kBinaryLogBlockHeaderBytes;
  if (payload_crc != crc32_of(payload, n)) {
    bad_records_ += count;
    set_tail(BinaryTail::kCorrupt,
             "payload CRC mismatch (" + std::to_string(count) + " records dropped)");
    return false;
  }
  // Decoding is viewing: the record layout is ImuSample's (see the asserts above), the payload
  // starts at a multiple of 32 bytes from the chunk's start, and the chunk is an array of
  // unsigned char, which implicitly creates the ImuSample objects read through this pointer.
  records_ = std::launder(reinterpret_cast<const ImuSample*>(payload));
  chunk_pos_ += kBinaryLogBlockHeaderBytes + n;
  offset_ += kBinaryLogBlockHeaderBytes + n;
  ++block_index_;
  count_ = count;
  index_ = 0;
  return true;
}

bool BinaryLogReader::next(ImuSample& out) {
  if (index_ == count_) {
    if (done_ || !load_block()) return false;
  }
  out = records_[index_++];
  ++position_;
  return true;
}

std::span<const ImuSample> BinaryLogReader::next_block() {
  if (index_ == count_) {
    if (done_ || !load_block()) return {};
  }
  const std::span<const ImuSample> rest(records_ + index_, count_ - index_);
  position_ += rest.size();
  index_ = count_;
  return rest;
}

std::size_t BinaryLogReader::next_batch(std::span<ImuSample> out) {
  std::size_t n = 0;
  while (n < out.size()) {
    if (index_ == count_) {
      if (done_ || !load_block()) break;
    }
    const std::size_t k = std::min<std::size_t>(out.size() - n, count_ - index_);
    std::copy_n(records_ + index_, k, out.data() + n);
    index_ += static_cast<std::uint32_t>(k);
    position_ += k;
    n += k;
  }
  return n;
}

}  // namespace ahrs::drivers
