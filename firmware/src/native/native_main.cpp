// softgrip-native-harness: the firmware's portable core on the host, in lockstep with the Python plant.
// Speaks host/softgrip/emulator/harness/lockstep.h over stdin/stdout, like the simavr harness.
//
//   softgrip-native-harness --eeprom FILE [--mcusr N --cycle-base N --after-reset]
//
// Simulated time: 16 MHz cycles. The 1 kHz tick runs app::tick() every 16000 cycles, app::poll() runs every
// 10 us (the main loop), UART bytes move at the line rate (10 bits per byte at SG_BAUD) through queues of the
// firmware's configured sizes. A reset re-executes this program so every static in the core starts afresh,
// as on the MCU; the EEPROM image lives in FILE and survives.
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "app.h"
#include "config.h"
#include "lockstep.h"
#include "native_board.h"
#include "plant_loop.h"

namespace board {

State s;

namespace {
std::vector<uint8_t> out;                 // pending lockstep output
uint8_t tx_run[255];
int tx_len = 0;
uint8_t txq[cfg::UART_TX_SIZE];
uint16_t tx_head = 0, tx_count = 0;
uint8_t rxq[cfg::UART_RX_SIZE];
uint16_t rx_head = 0, rx_count = 0;
std::vector<uint8_t> line;                // host bytes not yet "on the wire"
size_t line_pos = 0;
uint8_t eeprom[EEPROM_BYTES];
int eeprom_fd = -1;
std::string eeprom_path;
uint32_t rx_bytes = 0, tx_bytes = 0, rx_overruns_total = 0, resets = 0;
uint16_t adc_units[16];
uint32_t vref_units = 50000;
constexpr uint64_t CYCLES_PER_BYTE = F_CPU_HZ * 10 / cfg::BAUD;
constexpr uint64_t TICK_CYCLES = F_CPU_HZ / cfg::TICK_HZ;
constexpr uint64_t POLL_CYCLES = 160;

// Appends bytes to the pending output.
void put(const void* p, size_t n) {
  const uint8_t* b = static_cast<const uint8_t*>(p);
  out.insert(out.end(), b, b + n);
}
// Appends one byte.
void put8(uint8_t v) { out.push_back(v); }
// Appends a little-endian integer of n bytes.
void put_le(uint64_t v, int n) {
  for (int i = 0; i < n; i++) put8((uint8_t)(v >> (8 * i)));
}
// Moves pending UART bytes into one 'T' event.
void flush_tx() {
  if (!tx_len) return;
  put8('T');
  put8((uint8_t)tx_len);
  put(tx_run, (size_t)tx_len);
  tx_len = 0;
}
// Writes the pending output to stdout.
void flush_out() {
  flush_tx();
  size_t done = 0;
  while (done < out.size()) {
    ssize_t w = write(1, out.data() + done, out.size() - done);
    if (w <= 0) exit(0);
    done += (size_t)w;
  }
  out.clear();
}
// Recomputes the 10-bit codes: the datasheet's ideal ADC, round(V * 1024 / Vref), clipped to 1023.
void update_adc() {
  for (int i = 0; i < 16; i++) {
    uint64_t code = vref_units ? ((uint64_t)adc_units[i] * 2048u + vref_units) / (2u * vref_units) : 0;
    s.adc[i] = (uint16_t)(code > 1023 ? 1023 : code);
  }
}
}  // namespace

// Emits a port write event ('P': cycle, port letter, value).
void emit_port(char port, uint8_t value) {
  flush_tx();
  put8('P');
  put_le(s.cycle, 8);
  put8((uint8_t)port);
  put8(value);
  if (pl_running) pl_edge(s.cycle, port, value);
}

// Emits a pump duty event ('M': cycle, duty in 1/65535).
void emit_pump(uint8_t duty255) {
  flush_tx();
  put8('M');
  put_le(s.cycle, 8);
  uint32_t duty = (uint32_t)duty255 * 65535u / 255u;
  put_le(duty, 2);
  if (pl_running) pl_edge(s.cycle, 'M', duty);
}

// Queues n bytes for the UART, or nothing when they do not all fit.
bool tx_push(const uint8_t* data, uint8_t n) {
  if ((uint16_t)(cfg::UART_TX_SIZE - tx_count) < n) return false;
  for (uint8_t i = 0; i < n; i++) {
    txq[(tx_head + tx_count) % cfg::UART_TX_SIZE] = data[i];
    tx_count++;
  }
  return true;
}

// Free bytes in the transmit queue.
uint16_t tx_free() { return (uint16_t)(cfg::UART_TX_SIZE - tx_count); }

// True while the receive queue holds a byte.
bool rx_waiting() { return rx_count != 0; }

// Takes one received byte if there is one.
bool rx_pop(uint8_t& b) {
  if (!rx_count) return false;
  b = rxq[rx_head];
  rx_head = (uint16_t)((rx_head + 1) % cfg::UART_RX_SIZE);
  rx_count--;
  return true;
}

// Reads n bytes of the emulated EEPROM (0xFF beyond its end).
void eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n) {
  for (uint16_t i = 0; i < n; i++) dst[i] = (uint32_t)addr + i < EEPROM_BYTES ? eeprom[addr + i] : 0xFF;
}

// Writes n bytes of the emulated EEPROM and its backing file.
void eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n) {
  for (uint16_t i = 0; i < n && (uint32_t)addr + i < EEPROM_BYTES; i++) eeprom[addr + i] = src[i];
  if (eeprom_fd >= 0 && addr < EEPROM_BYTES) {
    uint16_t len = (uint16_t)((uint32_t)addr + n > EEPROM_BYTES ? EEPROM_BYTES - addr : n);
    if (pwrite(eeprom_fd, eeprom + addr, len, addr) != (ssize_t)len) perror("softgrip-native-harness: eeprom");
  }
}

namespace {
// One byte-time on the wire: a host byte lands in the receive queue, a queued byte leaves.
void uart_byte_time() {
  if (line_pos < line.size()) {
    uint8_t b = line[line_pos++];
    rx_bytes++;
    if (rx_count == cfg::UART_RX_SIZE) {
      s.rx_overflows++;
      rx_overruns_total++;
    } else {
      rxq[(rx_head + rx_count) % cfg::UART_RX_SIZE] = b;
      rx_count++;
    }
    if (line_pos == line.size()) {
      line.clear();
      line_pos = 0;
    }
  }
  if (tx_count) {
    tx_run[tx_len++] = txq[tx_head];
    tx_head = (uint16_t)((tx_head + 1) % cfg::UART_TX_SIZE);
    tx_count--;
    tx_bytes++;
    if (tx_len == (int)sizeof tx_run) flush_tx();
  }
}

// Runs the board for n cycles: main-loop polls every 10 us when there is work, ticks every 1 ms, UART bytes at the line rate.
void run_cycles(uint64_t n) {
  uint64_t target = s.cycle + n;
  while (s.cycle < target) {
    uint64_t since = s.cycle - s.boot_cycle;
    uint64_t next_tick = (since / TICK_CYCLES + 1) * TICK_CYCLES + s.boot_cycle;
    uint64_t next_byte = (since / CYCLES_PER_BYTE + 1) * CYCLES_PER_BYTE + s.boot_cycle;
    uint64_t next_poll = s.cycle + POLL_CYCLES;
    uint64_t next = next_tick < next_byte ? next_tick : next_byte;
    if (next_poll < next) next = next_poll;
    if (next > target) next = target;
    s.cycle = next;
    if (s.cycle == next_byte) uart_byte_time();
    bool ticked = s.cycle == next_tick;
    if (ticked) app::tick();
    if (ticked || app::has_work()) app::poll();  // a poll with neither would find nothing to do
  }
}

// Appends 'D' with the cycle count: the end of a command's answer.
void put_done() {
  flush_tx();
  put8('D');
  put_le(s.cycle, 8);
}

// Sets analog input `index` (0..15) or the ADC reference (LS_VREF_INDEX), in 100 uV units.
void set_analog(uint8_t index, uint32_t units) {
  if (index == LS_VREF_INDEX) vref_units = units;
  else if (index < 16) adc_units[index] = (uint16_t)(units > 65535 ? 65535 : units);
  update_adc();
}

// Reads exactly n bytes from stdin; exits when Python has gone.
void read_exact(void* p, size_t n) {
  uint8_t* b = static_cast<uint8_t*>(p);
  while (n) {
    ssize_t r = read(0, b, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) exit(0);
    b += r;
    n -= (size_t)r;
  }
}
// The 'L' command: a batch of steps with the plant inside the harness (plant_loop.h), then 'Y' and 'D'.
void run_batch() {
  uint32_t step_cycles;
  uint32_t steps = pl_begin(read_exact, s.cycle, &step_cycles);
  for (uint32_t i = 0; i < steps; i++) {
    run_cycles(step_cycles);
    pl_end_step(s.cycle, i, set_analog);
  }
  flush_tx();
  pl_finish(put);
  put_done();
}

// Reads a little-endian integer of n bytes from stdin.
uint64_t read_le(int n) {
  uint8_t b[8];
  uint64_t v = 0;
  read_exact(b, (size_t)n);
  for (int i = n - 1; i >= 0; i--) v = (v << 8) | b[i];
  return v;
}

// A reset: re-execute this program (fresh statics), keeping cycle count, EEPROM file and pipes.
[[noreturn]] void reexec(const char* self, uint8_t mcusr) {
  if (eeprom_fd >= 0) fsync(eeprom_fd);
  flush_out();
  std::string m = std::to_string(mcusr), c = std::to_string(s.cycle), r = std::to_string(resets + 1);
  std::string e = std::to_string(s.estop_pressed ? 1 : 0), v = std::to_string(vref_units);
  std::vector<std::string> args = {self, "--eeprom", eeprom_path, "--mcusr", m, "--cycle-base", c,
                                   "--resets", r, "--estop", e, "--vref", v, "--after-reset"};
  for (int i = 0; i < 16; i++) args.push_back(std::to_string(adc_units[i]));
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(&a[0]);
  argv.push_back(nullptr);
  execv("/proc/self/exe", argv.data());
  perror("softgrip-native-harness: execv");
  exit(3);
}

// Sends the 'S' statistics event.
void send_stats() {
  flush_tx();
  put8('S');
  put_le(s.cycle, 8);
  put_le(s.ticks, 8);
  put_le(0, 8);   // tick_sum: host instructions are not AVR cycles
  put_le(0, 4);   // tick_max
  put_le(0, 4);   // tick_last
  put_le(rx_overruns_total, 4);
  put_le(rx_bytes, 4);
  put_le(tx_bytes, 4);
  put_le(resets, 4);
  put_le(CYCLES_PER_BYTE, 4);
}
}  // namespace
}  // namespace board

// Runs the core against the lockstep protocol on stdin/stdout.
int main(int argc, char** argv) {
  using namespace board;
  uint8_t mcusr = 0x01;  // power-on
  bool after_reset = false;
  std::vector<uint32_t> analog;
  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    if (a == "--eeprom" && i + 1 < argc) eeprom_path = argv[++i];
    else if (a == "--mcusr" && i + 1 < argc) mcusr = (uint8_t)atoi(argv[++i]);
    else if (a == "--cycle-base" && i + 1 < argc) s.cycle = strtoull(argv[++i], nullptr, 10);
    else if (a == "--resets" && i + 1 < argc) resets = (uint32_t)atoi(argv[++i]);
    else if (a == "--estop" && i + 1 < argc) s.estop_pressed = atoi(argv[++i]) != 0;
    else if (a == "--vref" && i + 1 < argc) vref_units = (uint32_t)strtoul(argv[++i], nullptr, 10);
    else if (a == "--after-reset") after_reset = true;
    else analog.push_back((uint32_t)strtoul(argv[i], nullptr, 10));
  }
  for (size_t i = 0; i < analog.size() && i < 16; i++) adc_units[i] = (uint16_t)analog[i];
  memset(eeprom, 0xFF, sizeof eeprom);
  if (!eeprom_path.empty()) {
    eeprom_fd = open(eeprom_path.c_str(), O_RDWR | O_CREAT, 0644);
    if (eeprom_fd < 0) {
      perror("softgrip-native-harness: eeprom file");
      return 2;
    }
    ssize_t got = pread(eeprom_fd, eeprom, EEPROM_BYTES, 0);
    if (got < (ssize_t)EEPROM_BYTES) {   // a new (or short) image: erased bytes read 0xFF
      memset(eeprom + (got > 0 ? got : 0), 0xFF, EEPROM_BYTES - (size_t)(got > 0 ? got : 0));
      if (pwrite(eeprom_fd, eeprom, EEPROM_BYTES, 0) != (ssize_t)EEPROM_BYTES) perror("softgrip-native-harness");
    }
  }
  update_adc();
  s.boot_cycle = s.cycle;
  // Outputs start released (all low) after a reset, as the MCU's pins do.
  emit_port('A', 0);
  emit_port('C', 0);
  emit_port('B', 0);
  emit_pump(0);
  app::init(mcusr);
  if (after_reset) put_done();
  flush_out();

  for (;;) {
    uint8_t op;
    read_exact(&op, 1);
    switch (op) {
      case 'A':
        run_cycles(read_le(4));
        put_done();
        break;
      case 'V': {
        uint8_t idx = (uint8_t)read_le(1);
        set_analog(idx, (uint32_t)read_le(4));
        continue;
      }
      case 'K': pl_load(read_exact); continue;
      case 'L': run_batch(); break;
      case 'U': {
        uint16_t n = (uint16_t)read_le(2);
        std::vector<uint8_t> buf(n);
        read_exact(buf.data(), n);
        line.insert(line.end(), buf.begin(), buf.end());
        continue;
      }
      case 'E': s.estop_pressed = read_le(1) == 0; continue;
      case 'X': reexec(argv[0], (uint8_t)read_le(1));
      case 'S': send_stats(); break;
      case 'W': {
        uint16_t addr = (uint16_t)read_le(2), n = (uint16_t)read_le(2);
        std::vector<uint8_t> buf(n);
        read_exact(buf.data(), n);
        eeprom_write(addr, buf.data(), n);
        continue;
      }
      case 'R': {
        uint16_t addr = (uint16_t)read_le(2), n = (uint16_t)read_le(2);
        std::vector<uint8_t> buf(n);
        eeprom_read(addr, buf.data(), n);
        flush_tx();
        put8('R');
        put_le(n, 2);
        put(buf.data(), n);
        break;
      }
      case 'Q': flush_out(); return 0;
      default: fprintf(stderr, "softgrip-native-harness: bad command 0x%02x\n", op); return 2;
    }
    flush_out();
  }
}
