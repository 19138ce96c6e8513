// A stand-in Dynamixel X-series bus for the bus tests, written from the
// ROBOTIS e-Manual (Protocol 2.0; the X-series control table)
// independently of the driver: its own bit-by-bit CRC-16, its own stuffing
// and packet parsing. Each servo has a control table; the bus answers Ping,
// Read, Write (status at Status Return Level 2), Sync Read (one status per
// listed id, in order), Sync Write and Reboot. Torque on makes Present
// Position follow Goal Position at once. A Hardware Error Status sets the
// alert bit in every status. Knobs inject faults: replies dropped or
// tampered with, garbage before a reply, an adapter's echo, a forced error
// number.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "support/memory_stream.hpp"

namespace swingspin::servo_test {

class FakeDynamixelBus {
 public:
  using Bytes = test::MemoryStream::Bytes;

  struct Instruction {
    std::uint8_t id = 0;
    std::uint8_t instruction = 0;
    Bytes params;  ///< unstuffed
  };

  struct Servo {
    std::array<std::uint8_t, 256> table{};
    std::uint8_t forced_error = 0;  ///< error number put in every status (0: none)
  };

  std::map<std::uint8_t, Servo> servos;
  std::vector<Instruction> received;
  int drop_replies = 0;  ///< replies to the next this many instructions lost
  /// Instructions the servos never see (as one the line corrupted).
  std::function<bool(const Instruction&)> lose;
  std::function<Bytes(const Bytes&)> tamper;  ///< rewrites one instruction's whole reply
  Bytes garbage_before_reply;                 ///< sent before every reply
  bool echo = false;                          ///< the adapter echoes every instruction back
  int reboots = 0;

  void add(std::uint8_t id, std::int32_t present = 2048) {
    Servo s;
    set16(s, 0, 1030);  // model number: XM430-W350
    s.table[6] = 38;    // firmware version
    s.table[7] = id;
    s.table[8] = 1;      // 57600
    s.table[9] = 250;    // return delay: 500 us
    s.table[11] = 3;     // position control
    set32(s, 48, 4095);  // max position limit
    set32(s, 52, 0);     // min position limit
    s.table[68] = 2;     // status return level
    set32(s, 116, present);
    set32(s, 132, present);
    servos[id] = s;
  }

  test::MemoryStream::Responder responder() {
    return [this](const Bytes& w) { return receive(w); };
  }

  static void set16(Servo& s, std::size_t addr, std::uint16_t v) {
    s.table[addr] = static_cast<std::uint8_t>(v & 0xFFU);
    s.table[addr + 1] = static_cast<std::uint8_t>(v >> 8U);
  }
  static void set32(Servo& s, std::size_t addr, std::int32_t v) {
    const auto u = static_cast<std::uint32_t>(v);
    for (std::size_t i = 0; i < 4; ++i) {
      s.table[addr + i] = static_cast<std::uint8_t>((u >> (8 * i)) & 0xFFU);
    }
  }
  static std::int32_t get32(const Servo& s, std::size_t addr) {
    std::uint32_t u = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      u |= static_cast<std::uint32_t>(s.table[addr + i]) << (8 * i);
    }
    return static_cast<std::int32_t>(u);
  }

  /// CRC-16 (poly 0x8005, init 0, MSB first) one bit at a time.
  static std::uint16_t crc_reference(const Bytes& bytes) {
    unsigned crc = 0;
    for (const std::uint8_t b : bytes) {
      for (int bit = 7; bit >= 0; --bit) {
        const unsigned in = (static_cast<unsigned>(b) >> static_cast<unsigned>(bit)) & 1U;
        const unsigned top = (crc >> 15U) & 1U;
        crc = (crc << 1U) & 0xFFFFU;
        if ((top ^ in) != 0) {
          crc ^= 0x8005U;
        }
      }
    }
    return static_cast<std::uint16_t>(crc);
  }

  /// A packet with stuffing and CRC: header, id, LEN, `first` (INST, or
  /// 0x55 and ERR), params.
  static Bytes packet(std::uint8_t id, const Bytes& first_and_params) {
    Bytes payload;
    int run = 0;
    for (std::size_t i = 0; i < first_and_params.size(); ++i) {
      const std::uint8_t b = first_and_params[i];
      payload.push_back(b);
      if (b == 0xFF) {
        ++run;
      } else if (b == 0xFD && run >= 2) {
        payload.push_back(0xFD);
        run = 0;
      } else {
        run = 0;
      }
    }
    const std::size_t len = payload.size() + 2;
    Bytes p;
    p.reserve(payload.size() + 9);
    for (const std::uint8_t b :
         {std::uint8_t{0xFF}, std::uint8_t{0xFF}, std::uint8_t{0xFD}, std::uint8_t{0x00}, id,
          static_cast<std::uint8_t>(len & 0xFFU), static_cast<std::uint8_t>(len >> 8U)}) {
      p.push_back(b);
    }
    for (const std::uint8_t b : payload) {
      p.push_back(b);
    }
    const std::uint16_t crc = crc_reference(p);
    p.push_back(static_cast<std::uint8_t>(crc & 0xFFU));
    p.push_back(static_cast<std::uint8_t>(crc >> 8U));
    return p;
  }

  static Bytes status(std::uint8_t id, std::uint8_t error, const Bytes& params) {
    Bytes body;
    body.reserve(params.size() + 2);
    body.push_back(0x55);
    body.push_back(error);
    for (const std::uint8_t b : params) {
      body.push_back(b);
    }
    return packet(id, body);
  }

  /// Instructions received with this instruction byte.
  [[nodiscard]] std::vector<Instruction> of(std::uint8_t instruction) const {
    std::vector<Instruction> r;
    for (const Instruction& i : received) {
      if (i.instruction == instruction) {
        r.push_back(i);
      }
    }
    return r;
  }

 private:
  static std::size_t u16(const Bytes& b, std::size_t at) {
    return static_cast<std::size_t>(b[at]) | (static_cast<std::size_t>(b[at + 1]) << 8U);
  }

  std::uint8_t error_byte(const Servo& s) const {
    return static_cast<std::uint8_t>((s.table[70] != 0 ? 0x80U : 0U) | s.forced_error);
  }

  Bytes read_status(std::uint8_t id, std::size_t addr, std::size_t len) {
    const Servo& s = servos.at(id);
    Bytes data(s.table.begin() + static_cast<std::ptrdiff_t>(addr),
               s.table.begin() + static_cast<std::ptrdiff_t>(addr + len));
    return status(id, error_byte(s), data);
  }

  void write_table(Servo& s, std::size_t addr, const Bytes& data, std::size_t from) {
    for (std::size_t i = from; i < data.size() && addr < s.table.size(); ++i, ++addr) {
      s.table[addr] = data[i];
    }
    if (s.table[64] != 0) {
      set32(s, 132, get32(s, 116));
    }
  }

  /// The instruction packets of one write, in order (the driver may send
  /// two in one write: a Sync Write and the Sync Read that checks it); the
  /// replies in the same order, as the servos on a bus give them.
  Bytes receive(const Bytes& w) {
    Bytes out;
    std::size_t at = 0;
    while (at + 10 <= w.size() && w[at] == 0xFF && w[at + 1] == 0xFF && w[at + 2] == 0xFD &&
           w[at + 3] == 0x00) {
      const std::size_t end = at + 7 + u16(w, at + 5);
      if (end > w.size()) {
        break;
      }
      const Bytes reply = receive_one(Bytes(w.begin() + static_cast<std::ptrdiff_t>(at),
                                            w.begin() + static_cast<std::ptrdiff_t>(end)));
      out.insert(out.end(), reply.begin(), reply.end());
      at = end;
    }
    if (at == 0) {
      return receive_one(w);  // not a packet: as it is (refused below)
    }
    return out;
  }

  Bytes receive_one(const Bytes& w) {
    Bytes out;
    // Parse one instruction packet.
    if (w.size() < 10 || w[0] != 0xFF || w[1] != 0xFF || w[2] != 0xFD || w[3] != 0x00) {
      return out;
    }
    const std::size_t len = u16(w, 5);
    if (w.size() != 7 + len) {
      return out;
    }
    const Bytes covered(w.begin(), w.end() - 2);
    if (crc_reference(covered) != (w[w.size() - 2] | (w[w.size() - 1] << 8U))) {
      return out;
    }
    Instruction ins;
    ins.id = w[4];
    ins.instruction = w[7];
    int run = 0;
    bool skip_stuffing = false;
    for (std::size_t i = 8; i + 2 < w.size(); ++i) {
      const std::uint8_t b = w[i];
      if (skip_stuffing) {
        skip_stuffing = false;
        if (b == 0xFD) {
          continue;
        }
      }
      ins.params.push_back(b);
      if (b == 0xFF) {
        ++run;
      } else if (b == 0xFD && run >= 2) {
        skip_stuffing = true;
        run = 0;
      } else {
        run = 0;
      }
    }
    received.push_back(ins);
    if (echo) {
      out = w;
    }
    if (lose && lose(ins)) {
      return out;
    }
    Bytes reply = respond(ins);
    if (reply.empty()) {
      return out;
    }
    if (tamper) {
      reply = tamper(reply);
    }
    if (drop_replies > 0) {
      --drop_replies;
      return out;
    }
    out.insert(out.end(), garbage_before_reply.begin(), garbage_before_reply.end());
    out.insert(out.end(), reply.begin(), reply.end());
    return out;
  }

  Bytes respond(const Instruction& ins) {
    const Bytes& p = ins.params;
    Bytes reply;
    auto has = [&](std::uint8_t id) { return servos.count(id) != 0; };
    switch (ins.instruction) {
      case 0x01:  // Ping
        if (has(ins.id)) {
          const Servo& s = servos.at(ins.id);
          reply = status(ins.id, error_byte(s), {s.table[0], s.table[1], s.table[6]});
        }
        break;
      case 0x02:  // Read
        if (has(ins.id) && p.size() == 4) {
          reply = read_status(ins.id, u16(p, 0), u16(p, 2));
        }
        break;
      case 0x03:  // Write
        if (has(ins.id) && p.size() >= 3) {
          Servo& s = servos.at(ins.id);
          const std::size_t addr = u16(p, 0);
          std::uint8_t err = error_byte(s);
          if (addr < 64 && s.table[64] != 0) {
            err |= 7;  // access error: EEPROM with torque on
          } else {
            write_table(s, addr, p, 2);
          }
          if (s.table[68] == 2) {
            reply = status(ins.id, err, {});
          }
        }
        break;
      case 0x08:  // Reboot
        if (has(ins.id)) {
          Servo& s = servos.at(ins.id);
          reply = status(ins.id, error_byte(s), {});
          s.table[64] = 0;
          s.table[70] = 0;
          ++reboots;
        }
        break;
      case 0x82:  // Sync Read
        if (p.size() >= 5) {
          const std::size_t addr = u16(p, 0);
          const std::size_t n = u16(p, 2);
          for (std::size_t i = 4; i < p.size(); ++i) {
            if (has(p[i])) {
              const Bytes r = read_status(p[i], addr, n);
              reply.insert(reply.end(), r.begin(), r.end());
            }
          }
        }
        break;
      case 0x83:  // Sync Write
        if (p.size() >= 4) {
          const std::size_t addr = u16(p, 0);
          const std::size_t n = u16(p, 2);
          for (std::size_t i = 4; i + 1 + n <= p.size(); i += n + 1) {
            if (has(p[i])) {
              Bytes data(p.begin() + static_cast<std::ptrdiff_t>(i + 1),
                         p.begin() + static_cast<std::ptrdiff_t>(i + 1 + n));
              write_table(servos.at(p[i]), addr, data, 0);
            }
          }
        }
        break;
      default:
        break;
    }
    return reply;
  }
};

}  // namespace swingspin::servo_test
