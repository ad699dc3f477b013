// Snapshots: a controller's whole state as a trivially copyable object of fixed capacity, so a
// restart goes on where the last run stopped, bit for bit (README "Snapshots and warm start").
//
//   Snapshot<double, 1, 1, 4> s;                   // fixed sizes: sized exactly, no heap
//   controller.snapshot(s);                        // noexcept, no allocation
//   ... memcpy(&s) to storage, power cycle, configure a controller with the same configuration ...
//   if (SnapshotStatus r = other.restore(s); !r) log(r.field, r.message);
//
// What is saved: every state, as each component's visit_state() lists it (filters, manifold or
// reference model, a-hat, the fault detectors, the engagement flags, the last status, the
// StepCounters), plus a header: a format version, the Scalar and the sizes, the law, the
// configuration's fingerprint (one hash per ControllerConfig field, config_fields.hpp) and a
// checksum. restore() refuses a snapshot of another format, precision, law, size or configuration
// and names what differs ("law.dead_zone"); the configuration itself is not saved (the controller
// restored into holds it).
//
// The bytes are those of the machine that wrote them (IEEE floats, its byte order: a snapshot from
// a machine of the other byte order is refused as such). Bytes past size() are unspecified.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include <Eigen/Core>

#include "config_fields.hpp"
#include "status.hpp"
#include "types.hpp"

namespace skyreach {

inline constexpr std::uint32_t snapshot_magic = 0x534B5953u;  // "SYKS" in memory on little-endian
inline constexpr std::uint16_t snapshot_format_version = 1;

// What snapshot() or restore() did.
enum class SnapshotCode : std::uint8_t {
  Ok = 0,
  NotConfigured,      // the controller is not configured: it has no state to save or to restore into
  TooLarge,           // snapshot(): the state does not fit the Snapshot's capacity
  NotASnapshot,       // not a snapshot's header (wrong magic, or written with the other byte order)
  FormatMismatch,     // another format version, configuration field list or state layout
  Corrupt,            // checksum, state size or a flag's value does not hold
  PrecisionMismatch,  // written by a controller of another Scalar
  LawMismatch,        // written by the other controller (model-reaching vs model-reference)
  SizeMismatch,       // another number of DOF, actuators or parameters
  ConfigMismatch,     // a configuration field differs (named in `field`)
};

inline const char* to_string(SnapshotCode c) {
  switch (c) {
    case SnapshotCode::Ok: return "ok";
    case SnapshotCode::NotConfigured: return "not configured";
    case SnapshotCode::TooLarge: return "too large";
    case SnapshotCode::NotASnapshot: return "not a snapshot";
    case SnapshotCode::FormatMismatch: return "format mismatch";
    case SnapshotCode::Corrupt: return "corrupt";
    case SnapshotCode::PrecisionMismatch: return "precision mismatch";
    case SnapshotCode::LawMismatch: return "law mismatch";
    case SnapshotCode::SizeMismatch: return "size mismatch";
    case SnapshotCode::ConfigMismatch: return "configuration mismatch";
  }
  return "unknown";
}

// Result of snapshot() / restore(): a code, the field that differs (a header field, or a
// configuration field as the bindings spell it) and a message (status.hpp).
using SnapshotStatus = BasicStatus<SnapshotCode, 320>;

// The header of every snapshot (no padding: its bytes are all defined).
struct SnapshotHeader {
  std::uint32_t magic;           // snapshot_magic
  std::uint16_t format_version;  // snapshot_format_version
  std::uint8_t scalar_bytes;     // sizeof(Scalar): 4 float, 8 double
  std::uint8_t law;              // SnapshotLaw
  std::int32_t dofs, actuators, parameters;
  std::uint32_t state_bytes;                    // bytes of data[] in use
  std::int32_t field_count;                     // configuration fields in the fingerprint
  std::uint32_t reserved;                       // 0 (covered by the checksum)
  std::uint64_t schema_hash;                    // config_schema_hash(law): the field list this was written with
  std::uint64_t config_hash;                    // ConfigFingerprint::config_hash
  std::uint64_t checksum;                       // FNV-1a of the header (this field 0) and data[0, state_bytes)
  StepCounters counters;                        // the controller's counters (also in the state; here to read them)
  std::uint32_t field_hash[max_config_fields];  // ConfigFingerprint::field
};
static_assert(std::is_trivially_copyable<SnapshotHeader>::value, "a header is copied as bytes");
static_assert(sizeof(SnapshotHeader) == 56 + sizeof(StepCounters) + 4 * max_config_fields,
              "SnapshotHeader has no padding");

// Bytes of state each controller saves (its visit_state()), for n DOF, r actuators, p parameters:
//   the shared law (AdaptiveLaw::visit_state): filters 3n + 2n, a-hat p, regressor signals 4n,
//     v-hat n, output and last good output 2r, fault detectors 8n Scalars and 6n + 1 int32 (and
//     2 flags), the StepCounters, the fault run and the recovery left (int32), 2 statuses and 4
//     flags;
//   model-reaching: manifold 2n, sigma-hat n;  model-reference: reference model 3n, e, e', s, x_r'' 4n.
// test_snapshot.cpp checks it against the visitors for every law, size and precision it builds.
template <typename Scalar>
constexpr std::size_t snapshot_state_bytes(SnapshotLaw law, int n, int r, int p) {
  const std::size_t N = static_cast<std::size_t>(n), R = static_cast<std::size_t>(r), P = static_cast<std::size_t>(p);
  const std::size_t scalars = 18 * N + 2 * R + P + (law == SnapshotLaw::ModelReference ? 7 * N : 3 * N);
  const std::size_t int32s = 6 * N + 3;
  const std::size_t bytes = sizeof(StepCounters) + 2 + 2 + 4;
  return scalars * sizeof(Scalar) + int32s * sizeof(std::int32_t) + bytes;
}

// Sizes the default capacity assumes for a Dynamic one: a 6-DOF platform with 8 actuators and
// symmetric M, C, K with friction (69 parameters).
inline constexpr int snapshot_default_dofs = 6;
inline constexpr int snapshot_default_actuators = 8;
inline constexpr int snapshot_default_parameters = 69;

// The default capacity: exact for fixed sizes (the larger of the two laws: the model-reference one,
// which the model-reaching controller undercuts by 4n Scalars); a Dynamic size takes the default
// above. A controller whose state does not fit gets SnapshotCode::TooLarge from snapshot(), naming
// the capacity it needs.
template <typename Scalar, int NDof, int NAct, int NPar>
constexpr std::size_t default_snapshot_capacity() {
  return snapshot_state_bytes<Scalar>(SnapshotLaw::ModelReference, NDof == Dynamic ? snapshot_default_dofs : NDof,
                                      NAct == Dynamic ? snapshot_default_actuators : NAct,
                                      NPar == Dynamic ? snapshot_default_parameters : NPar);
}

// A controller's state: the header and Capacity bytes of state. Trivially copyable: store it,
// send it or memcpy it as it is (size() bytes from its start are the whole snapshot).
template <typename Scalar, int NDof, int NAct, int NPar,
          std::size_t Capacity = default_snapshot_capacity<Scalar, NDof, NAct, NPar>()>
struct Snapshot {
  static_assert(Capacity > 0, "a snapshot needs some capacity");
  static constexpr std::size_t capacity = Capacity;

  SnapshotHeader header;
  unsigned char data[Capacity];

  // Bytes from the start of the object that hold the snapshot (header and state in use).
  std::size_t size() const noexcept { return sizeof(SnapshotHeader) + header.state_bytes; }
  // What a caller that copied size() bytes into a Snapshot needs to know about them.
  static constexpr std::size_t header_bytes = sizeof(SnapshotHeader);
};

namespace snapshot_detail {

template <typename T>
constexpr bool is_eigen_plain = std::is_base_of<Eigen::PlainObjectBase<T>, T>::value;

// Only these go into a snapshot: Eigen plain objects of trivially copyable scalars, and trivially
// copyable values (numbers, bools, StepStatus, plain structs such as StepCounters).
template <typename T>
std::size_t bytes_of(const T& x) noexcept {
  if constexpr (is_eigen_plain<T>) {
    static_assert(std::is_trivially_copyable<typename T::Scalar>::value, "state entries are copied as bytes");
    return static_cast<std::size_t>(x.size()) * sizeof(typename T::Scalar);
  } else {
    static_assert(std::is_trivially_copyable<T>::value, "state values are copied as bytes");
    static_assert(!std::is_enum<T>::value || std::is_same<T, StepStatus>::value,
                  "give this enum a range check in snapshot_detail::Reader");
    static_assert(!std::is_pointer<T>::value, "a pointer is not state");
    return std::is_same<T, bool>::value ? 1 : sizeof(T);
  }
}

// Sums the bytes of every state.
struct Counter {
  std::size_t bytes = 0;
  template <typename T>
  void operator()(const T& x) noexcept {
    bytes += bytes_of(x);
  }
};

// Copies every state into out (which has room: counted first).
struct Writer {
  unsigned char* out;
  std::size_t at = 0;
  template <typename T>
  void operator()(const T& x) noexcept {
    const std::size_t n = bytes_of(x);
    if constexpr (is_eigen_plain<T>) {
      if (n > 0) std::memcpy(out + at, x.data(), n);
    } else if constexpr (std::is_same<T, bool>::value) {
      out[at] = x ? 1 : 0;
    } else {
      std::memcpy(out + at, &x, n);
    }
    at += n;
  }
};

// Reads every state back: with apply = false it only checks the values (a flag is 0 or 1, a
// status one of StepStatus), so that a bad snapshot leaves the controller untouched.
struct Reader {
  const unsigned char* in;
  bool apply;
  std::size_t at = 0;
  bool ok = true;
  template <typename T>
  void operator()(T& x) noexcept {
    const std::size_t n = bytes_of(x);
    if constexpr (is_eigen_plain<T>) {
      if (apply && n > 0) std::memcpy(x.data(), in + at, n);
    } else if constexpr (std::is_same<T, bool>::value) {
      ok &= in[at] <= 1;
      if (apply) x = in[at] != 0;
    } else if constexpr (std::is_same<T, StepStatus>::value) {
      // A StepStatus, or the law's "no sample yet" (0xff, before the first step).
      ok &= in[at] < static_cast<unsigned>(step_status_count) || in[at] == 0xff;
      if (apply) std::memcpy(&x, in + at, n);
    } else {
      if (apply) std::memcpy(&x, in + at, n);
    }
    at += n;
  }
};

template <typename Snap>
std::uint64_t checksum_of(const Snap& s) noexcept {
  SnapshotHeader h = s.header;
  h.checksum = 0;
  std::uint64_t c = fingerprint_detail::fnv1a(fingerprint_detail::fnv_offset, &h, sizeof h);
  return fingerprint_detail::fnv1a(c, s.data, h.state_bytes);
}

inline const char* law_name(std::uint8_t law) {
  return law == static_cast<std::uint8_t>(SnapshotLaw::ModelReaching)    ? "model-reaching"
         : law == static_cast<std::uint8_t>(SnapshotLaw::ModelReference) ? "model-reference"
                                                                         : "unknown";
}

inline const char* precision_name(unsigned bytes) { return bytes == 4 ? "float" : bytes == 8 ? "double" : "unknown"; }

// snapshot() of either controller (Ctl: its visit_state(), configured(), sizes and counters()).
// The visitors only read here: visit_state() is one non-const list for both directions.
template <typename Scalar, typename Ctl, typename Snap>
SnapshotStatus take(const Ctl& ctl, SnapshotLaw law, const ConfigFingerprint& fingerprint, Snap& s) noexcept {
  static_assert(std::is_trivially_copyable<Snap>::value, "a Snapshot is copied as bytes");
  static_assert(std::is_standard_layout<Snap>::value, "a Snapshot is read as header then data");
  Ctl& self = const_cast<Ctl&>(ctl);
  if (!ctl.configured())
    return SnapshotStatus::error(SnapshotCode::NotConfigured, "configured",
                                 "the controller is not configured: configure() it first");
  Counter count;
  self.visit_state(count);
  if (count.bytes > Snap::capacity)
    return SnapshotStatus::error(SnapshotCode::TooLarge, "capacity",
                                 "this controller's state needs %zu bytes, the Snapshot holds %zu: use "
                                 "Snapshot<Scalar, NDof, NAct, NPar, %zu> (or larger)",
                                 count.bytes, Snap::capacity, count.bytes);
  SnapshotHeader& h = s.header;
  h = SnapshotHeader{};
  h.magic = snapshot_magic;
  h.format_version = snapshot_format_version;
  h.scalar_bytes = static_cast<std::uint8_t>(sizeof(Scalar));
  h.law = static_cast<std::uint8_t>(law);
  h.dofs = static_cast<std::int32_t>(ctl.dofs());
  h.actuators = static_cast<std::int32_t>(ctl.actuators());
  h.parameters = static_cast<std::int32_t>(ctl.parameters());
  h.state_bytes = static_cast<std::uint32_t>(count.bytes);
  h.field_count = fingerprint.field_count;
  h.schema_hash = config_schema_hash(law);
  h.config_hash = fingerprint.config_hash;
  h.counters = ctl.counters();
  for (int i = 0; i < max_config_fields; ++i) h.field_hash[i] = fingerprint.field[i];
  Writer w{s.data};
  self.visit_state(w);
  h.checksum = checksum_of(s);
  return SnapshotStatus{};
}

// restore() of either controller: every check first, then the state, all or nothing.
template <typename Scalar, typename Ctl, typename Snap>
SnapshotStatus restore(Ctl& ctl, SnapshotLaw law, const ConfigFingerprint& fingerprint, const Snap& s) noexcept {
  const SnapshotHeader& h = s.header;
  if (h.magic != snapshot_magic) {
    const std::uint32_t m = h.magic;
    const std::uint32_t swapped = (m >> 24) | ((m >> 8) & 0xff00u) | ((m << 8) & 0xff0000u) | (m << 24);
    return SnapshotStatus::error(SnapshotCode::NotASnapshot, "magic",
                                 swapped == snapshot_magic
                                     ? "the snapshot was written on a machine of the other byte order"
                                     : "not a skyreach snapshot (magic 0x%08x, expected 0x%08x)",
                                 static_cast<unsigned>(m), static_cast<unsigned>(snapshot_magic));
  }
  if (h.format_version != snapshot_format_version)
    return SnapshotStatus::error(SnapshotCode::FormatMismatch, "format_version",
                                 "the snapshot has format version %u, this build reads version %u",
                                 static_cast<unsigned>(h.format_version),
                                 static_cast<unsigned>(snapshot_format_version));
  if (h.state_bytes > Snap::capacity)
    return SnapshotStatus::error(SnapshotCode::Corrupt, "state_bytes",
                                 "the header claims %u bytes of state in a snapshot of capacity %zu: corrupt",
                                 static_cast<unsigned>(h.state_bytes), Snap::capacity);
  if (checksum_of(s) != h.checksum)
    return SnapshotStatus::error(SnapshotCode::Corrupt, "checksum",
                                 "the checksum does not match the snapshot's bytes: it is corrupt or truncated");
  if (h.scalar_bytes != sizeof(Scalar))
    return SnapshotStatus::error(SnapshotCode::PrecisionMismatch, "precision",
                                 "the snapshot is of a %s controller, this one computes in %s",
                                 precision_name(h.scalar_bytes), precision_name(sizeof(Scalar)));
  if (h.law != static_cast<std::uint8_t>(law))
    return SnapshotStatus::error(SnapshotCode::LawMismatch, "law",
                                 "the snapshot is of the %s controller, this is the %s one", law_name(h.law),
                                 law_name(static_cast<std::uint8_t>(law)));
  if (!ctl.configured())
    return SnapshotStatus::error(SnapshotCode::NotConfigured, "configured",
                                 "the controller is not configured: configure() it with the snapshot's configuration "
                                 "first");
  const struct {
    const char* name;
    std::int32_t saved;
    Eigen::Index here;
  } sizes[3] = {{"dofs", h.dofs, ctl.dofs()},
                {"actuators", h.actuators, ctl.actuators()},
                {"parameters", h.parameters, ctl.parameters()}};
  for (const auto& z : sizes)
    if (z.saved != z.here)
      return SnapshotStatus::error(SnapshotCode::SizeMismatch, z.name, "the snapshot has %d %s, this controller %d",
                                   static_cast<int>(z.saved), z.name, static_cast<int>(z.here));
  if (h.field_count != fingerprint.field_count || h.schema_hash != config_schema_hash(law))
    return SnapshotStatus::error(SnapshotCode::FormatMismatch, "field_count",
                                 "the snapshot was written with another list of configuration fields (%d, this "
                                 "build has %d): another skyreach version",
                                 static_cast<int>(h.field_count), static_cast<int>(fingerprint.field_count));
  if (h.config_hash != fingerprint.config_hash) {
    // Name the first field that differs, and how many others do.
    int first = -1, others = 0;
    for (int i = 0; i < fingerprint.field_count; ++i)
      if (h.field_hash[i] != fingerprint.field[i]) {
        if (first < 0)
          first = i;
        else
          ++others;
      }
    char name[64] = "configuration";
    if (first >= 0) config_field_name(law, first, name, sizeof name);
    char more[96] = "";
    if (others > 0) {
      char next[64];
      int second = -1;
      for (int i = first + 1; i < fingerprint.field_count && second < 0; ++i)
        if (h.field_hash[i] != fingerprint.field[i]) second = i;
      config_field_name(law, second, next, sizeof next);
      std::snprintf(more, sizeof more, " (and %d more: %s%s)", others, next, others > 1 ? ", ..." : "");
    }
    return SnapshotStatus::error(SnapshotCode::ConfigMismatch, name,
                                 "the snapshot was taken with another value of %s%s: restore it into a controller "
                                 "configured as the one that took it",
                                 name, more);
  }
  Counter count;
  ctl.visit_state(count);
  if (count.bytes != h.state_bytes)
    return SnapshotStatus::error(SnapshotCode::FormatMismatch, "state_bytes",
                                 "the snapshot holds %u bytes of state, this controller has %zu: another layout",
                                 static_cast<unsigned>(h.state_bytes), count.bytes);
  Reader check{s.data, false};
  ctl.visit_state(check);
  if (!check.ok)
    return SnapshotStatus::error(SnapshotCode::Corrupt, "state",
                                 "a flag or status in the snapshot has an impossible value: corrupt");
  Reader apply{s.data, true};
  ctl.visit_state(apply);
  return SnapshotStatus{};
}

}  // namespace snapshot_detail

}  // namespace skyreach
