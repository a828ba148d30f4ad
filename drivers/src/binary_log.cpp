#include "ahrs/drivers/binary_log.hpp"

#include <bit>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zlib.h>

#include "ahrs/core/error.hpp"

namespace ahrs::drivers {
namespace {

static_assert(std::endian::native == std::endian::little, "the binary log is little endian");
static_assert(sizeof(ImuSample) == kBinaryLogRecordBytes, "ImuSample layout changed");

constexpr char kBlockMagic[4] = {'B', 'L', 'K', '1'};
constexpr std::uint32_t kMaxRecordsPerBlock = 1u << 16;

std::uint32_t crc32_of(const unsigned char* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(n)));
}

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

// Record layout (header comment): field by field, so the format does not depend on padding.
void encode(const ImuSample& s, unsigned char* p) {
  put(p, s.t_ns);
  for (double x : s.gyro_rad_s) put(p, x);
  for (double x : s.accel_m_s2) put(p, x);
  for (double x : s.mag_uT) put(p, x);
  put(p, s.temperature_c);
  for (double x : s.truth_q_wxyz) put(p, x);
  put(p, s.flags);
  put(p, s.seq);
}

void decode(const unsigned char* p, ImuSample& s) {
  s.t_ns = get<std::int64_t>(p);
  for (double& x : s.gyro_rad_s) x = get<double>(p);
  for (double& x : s.accel_m_s2) x = get<double>(p);
  for (double& x : s.mag_uT) x = get<double>(p);
  s.temperature_c = get<double>(p);
  for (double& x : s.truth_q_wxyz) x = get<double>(p);
  s.flags = get<std::uint32_t>(p);
  s.seq = get<std::uint32_t>(p);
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
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw Error(path + ": cannot open (" + std::strerror(errno) + ")");
  unsigned char h[kBinaryLogHeaderBytes];
  const auto fail = [&](const std::string& why) {
    std::fclose(f_);
    f_ = nullptr;
    throw Error(path + ": " + why);
  };
  if (std::fread(h, 1, sizeof h, f_) != sizeof h) fail("binary log header is truncated");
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
  payload_.resize(std::size_t{per_block_} * kBinaryLogRecordBytes);
  offset_ = kBinaryLogHeaderBytes;
}

BinaryLogReader::~BinaryLogReader() {
  if (f_) std::fclose(f_);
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
  unsigned char h[kBinaryLogBlockHeaderBytes];
  const std::size_t got = std::fread(h, 1, sizeof h, f_);
  if (got == 0) {
    done_ = true;  // clean end of file
    return false;
  }
  if (got != sizeof h) {
    set_tail(BinaryTail::kTruncated, "truncated block header");
    return false;
  }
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
  if (std::fread(payload_.data(), 1, n, f_) != n) {
    bad_records_ += count;
    set_tail(BinaryTail::kTruncated, "truncated block (" + std::to_string(count) + " records)");
    return false;
  }
  if (payload_crc != crc32_of(payload_.data(), n)) {
    bad_records_ += count;
    set_tail(BinaryTail::kCorrupt,
             "payload CRC mismatch (" + std::to_string(count) + " records dropped)");
    return false;
  }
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
  decode(payload_.data() + std::size_t{index_++} * kBinaryLogRecordBytes, out);
  ++position_;
  return true;
}

}  // namespace ahrs::drivers
