#include "settings.h"

#include <string.h>

#include "crc16.h"
#include "platform.h"

namespace settings {

using proto::SETTING_COUNT;

// RAM layout: the per-channel settings (ids 0 .. PER_CHANNEL-1 in the schema) once per channel, then the global
// ones. init() checks the generated table has that order; otherwise no slots are used (the tests catch it).
static float values[MAX_SLOTS];
static uint8_t n_slots;

static constexpr uint8_t HEADER = 6;  // magic, version, count, channels, generation (u16 LE)
static uint16_t generation;           // of the image in use: 0 = none valid (defaults)
static bool save_active;
static uint16_t save_pos;             // step of the save (see save_target)
static uint16_t save_crc;
static uint16_t save_base;            // EEPROM address of the slot being written
static uint16_t save_generation;
static uint8_t last_write_tick;  // low byte of the tick of the last EEPROM write (spacing is a few ticks)
static bool wrote_once;
static uint16_t retry_pos;
static uint8_t retries;

// True when setting id exists once per channel.
static bool is_per_channel(uint8_t id) { return id < PER_CHANNEL; }
// First RAM slot of setting id.
static uint8_t base(uint8_t id) {
  return id < PER_CHANNEL ? (uint8_t)(id * cfg::CHANNELS) : (uint8_t)(PER_CHANNEL * cfg::CHANNELS + id - PER_CHANNEL);
}

// Checks the table order and loads the defaults.
void init() {
  n_slots = MAX_SLOTS;
  for (uint8_t id = 0; id < SETTING_COUNT; ++id) {
    proto::SettingInfo info;
    proto::setting_info(id, info);
    if ((info.per_channel != 0) != is_per_channel(id)) n_slots = 0;  // schema order changed: see the tests
  }
  save_active = false;
  wrote_once = false;
  generation = 0;
  load_defaults();
}

// Generation of the settings image in use (slot = generation % 2; 0 = none valid, defaults).
uint16_t image_generation() { return generation; }

// Number of RAM slots in use.
uint8_t slots() { return n_slots; }

// Loads every default from the flash table into RAM.
void load_defaults() {
  if (n_slots == 0) return;
  for (uint8_t id = 0; id < SETTING_COUNT; ++id) {
    proto::SettingInfo info;
    proto::setting_info(id, info);
    uint8_t n = is_per_channel(id) ? cfg::CHANNELS : 1;
    for (uint8_t c = 0; c < n; ++c) values[base(id) + c] = info.def;
  }
}

// Value of setting id for channel ch.
float get(uint8_t id, uint8_t ch) { return values[base(id) + (is_per_channel(id) ? ch : 0)]; }

// Checks id/channel addressing; returns a Status.
uint8_t check_address(uint8_t id, uint8_t ch, bool allow_all) {
  if (id >= SETTING_COUNT) return proto::Status::BAD_SETTING;
  if (is_per_channel(id)) {
    if (ch < cfg::CHANNELS || (allow_all && ch == proto::CHANNEL_ALL)) return proto::Status::OK;
    return proto::Status::BAD_CHANNEL;
  }
  return ch == proto::CHANNEL_ALL ? proto::Status::OK : proto::Status::BAD_CHANNEL;
}

// True when v lies inside the table's [min, max] (false for NaN).
static bool in_range(uint8_t id, float v) {
  proto::SettingInfo info;
  proto::setting_info(id, info);
  return v >= info.min && v <= info.max;
}

// Range-checks and stores a value.
uint8_t set(uint8_t id, uint8_t ch, float value) {
  uint8_t st = check_address(id, ch, true);
  if (st != proto::Status::OK) return st;
  if (save_active) return proto::Status::BUSY;
  if (!in_range(id, value)) return proto::Status::OUT_OF_RANGE;
  if (is_per_channel(id) && ch == proto::CHANNEL_ALL) {
    for (uint8_t c = 0; c < cfg::CHANNELS; ++c) values[base(id) + c] = value;
  } else {
    values[base(id) + (is_per_channel(id) ? ch : 0)] = value;
  }
  return proto::Status::OK;
}

// Size of the EEPROM image in bytes.
uint16_t image_size() { return (uint16_t)(HEADER + 4u * n_slots + 2u); }

// EEPROM address of slot k (0 or 1).
static uint16_t slot_base(uint8_t k) { return (uint16_t)(EEPROM_BASE + k * SLOT_BYTES); }

// True when generation a is newer than b (serial-number order: wraps at 65536).
static bool newer(uint16_t a, uint16_t b) { return (int16_t)(a - b) > 0; }

// Byte k of the header + values part of the image of generation gen.
static uint8_t image_byte(uint16_t k, uint16_t gen) {
  switch (k) {
    case 0: return IMAGE_MAGIC;
    case 1: return proto::SETTINGS_VERSION;
    case 2: return SETTING_COUNT;
    case 3: return cfg::CHANNELS;
    case 4: return (uint8_t)gen;
    case 5: return (uint8_t)(gen >> 8);
    default: {
      uint8_t b[4];
      memcpy(b, &values[(k - HEADER) / 4], 4);
      return b[(k - HEADER) % 4];
    }
  }
}

// Checks slot k: header, generation whose parity is the slot's, CRC, every value in range. Returns its
// generation, 0 when it is not a valid image.
static uint16_t slot_generation(uint8_t k) {
  uint16_t at = slot_base(k);
  uint8_t head[HEADER];
  platform::storage_read(at, head, HEADER);
  uint16_t gen = (uint16_t)(head[4] | (head[5] << 8));
  if (head[0] != IMAGE_MAGIC || head[1] != proto::SETTINGS_VERSION || head[2] != SETTING_COUNT ||
      head[3] != cfg::CHANNELS || gen == 0 || (gen & 1) != k)
    return 0;
  uint16_t body = (uint16_t)(HEADER + 4u * n_slots);
  uint16_t crc = crc16::compute(head, HEADER);
  for (uint16_t i = HEADER; i < body; i = (uint16_t)(i + 4)) {
    uint8_t b[4];
    platform::storage_read((uint16_t)(at + i), b, 4);
    crc = crc16::compute(b, 4, crc);
  }
  uint8_t c[2];
  platform::storage_read((uint16_t)(at + body), c, 2);
  if (crc != (uint16_t)(c[0] | (c[1] << 8))) return 0;
  for (uint8_t id = 0; id < SETTING_COUNT; ++id) {
    uint8_t n = is_per_channel(id) ? cfg::CHANNELS : 1;
    for (uint8_t ch = 0; ch < n; ++ch) {
      float v;
      platform::storage_read((uint16_t)(at + HEADER + 4u * (base(id) + ch)), (uint8_t*)&v, 4);
      if (!in_range(id, v)) return 0;
    }
  }
  return gen;
}

// Loads the newest valid of the two EEPROM slots; with neither valid loads defaults and returns false.
bool load() {
  uint16_t g0 = n_slots ? slot_generation(0) : 0, g1 = n_slots ? slot_generation(1) : 0;
  if (!g0 && !g1) {
    generation = 0;
    load_defaults();
    return false;
  }
  uint8_t k = (!g0 || (g1 && newer(g1, g0))) ? 1 : 0;
  generation = k ? g1 : g0;
  for (uint8_t s = 0; s < n_slots; ++s)
    platform::storage_read((uint16_t)(slot_base(k) + HEADER + 4u * s), (uint8_t*)&values[s], 4);
  return true;
}

// True while an EEPROM save is in progress.
bool saving() { return save_active; }

// True when the slot in use already holds every RAM value (a save would only renumber it).
static bool unchanged() {
  uint16_t at = (uint16_t)(slot_base((uint8_t)(generation & 1)) + HEADER);
  for (uint8_t s = 0; s < n_slots; ++s) {
    uint8_t b[4];
    platform::storage_read((uint16_t)(at + 4u * s), b, 4);
    if (memcmp(b, &values[s], 4) != 0) return false;
  }
  return true;
}

// Starts writing the next generation into the slot not holding the image in use (the power may fail at any
// byte: that slot is invalid until its last write, and the other one still holds the previous image). With
// nothing changed the slot in use is only read back.
uint8_t save_begin() {
  if (save_active) return proto::Status::BUSY;
  bool same = generation != 0 && unchanged();
  save_generation = same ? generation : (uint16_t)(generation + 1);
  if (save_generation == 0) save_generation = 2;  // 0 means "none"; keep the parity of slot 0
  save_base = slot_base((uint8_t)(save_generation & 1));
  uint16_t body = (uint16_t)(HEADER + 4u * n_slots);
  uint16_t crc = crc16::INIT;
  for (uint16_t k = 0; k < body; ++k) crc = crc16::update(crc, image_byte(k, save_generation));
  save_crc = crc;
  save_pos = same ? (uint16_t)(image_size() + 1) : 0;  // nothing changed: only the read-back check
  retry_pos = 0xFFFF;
  retries = 0;
  save_active = true;
  return proto::Status::OK;
}

// Byte k of the whole image being saved.
static uint8_t save_byte(uint16_t k) {
  uint16_t body = (uint16_t)(HEADER + 4u * n_slots);
  if (k == body) return (uint8_t)save_crc;
  if (k == body + 1) return (uint8_t)(save_crc >> 8);
  return image_byte(k, save_generation);
}

// Step `step` of a save: the image offset it writes and the value it wants there. Step 0 clears the magic
// (offset 0) so the slot reads as invalid from the first write on; steps 1 .. size-1 write the rest of the image
// in order; the last step writes the magic, which makes the slot valid only once everything else is in place.
static uint16_t save_target(uint16_t step, uint8_t* want) {
  uint16_t total = image_size();
  if (step == 0) {
    *want = IMAGE_MAGIC ^ 0xFF;
    return 0;
  }
  if (step == total) {
    *want = IMAGE_MAGIC;
    return 0;
  }
  *want = save_byte(step);
  return step;
}

// Advances the save by at most one written byte; true once when finished.
bool save_step(uint32_t now_ticks, uint8_t* status) {
  if (!save_active) return false;
  uint16_t total = image_size();
  // Skip bytes that already hold the right value (reads are fast); write at most one, spaced WRITE_SPACING ticks.
  while (save_pos <= total) {
    uint8_t want;
    uint16_t at = (uint16_t)(save_base + save_target(save_pos, &want));
    uint8_t have;
    platform::storage_read(at, &have, 1);
    if (have == want || (save_pos == 0 && have != IMAGE_MAGIC)) {  // step 0: anything but the magic will do
      ++save_pos;
      continue;
    }
    if (wrote_once && (uint8_t)((uint8_t)now_ticks - last_write_tick) < WRITE_SPACING) return false;
    if (retry_pos == save_pos && retries >= 3) {  // the byte does not stick: give up
      save_active = false;
      *status = proto::Status::EEPROM_ERROR;
      return true;
    }
    retries = retry_pos == save_pos ? (uint8_t)(retries + 1) : 1;
    retry_pos = save_pos;
    platform::storage_write(at, &want, 1);
    last_write_tick = (uint8_t)now_ticks;
    wrote_once = true;
    return false;  // checked again on the next pass; a byte that does not stick is caught by the retry limit
  }
  save_active = false;
  // Verify the whole image by reading it back; only then is the new generation the one in use.
  *status = proto::Status::OK;
  for (uint16_t k = 0; k < total; ++k) {
    uint8_t have;
    platform::storage_read((uint16_t)(save_base + k), &have, 1);
    if (have != save_byte(k)) *status = proto::Status::EEPROM_ERROR;
  }
  if (*status == proto::Status::OK) generation = save_generation;
  return true;
}

}  // namespace settings
