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

static constexpr uint8_t HEADER = 4;
static bool save_active;
static uint16_t save_pos;
static uint16_t save_crc;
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
  load_defaults();
}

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

// Byte k of the header + values part of the image.
static uint8_t image_byte(uint16_t k) {
  switch (k) {
    case 0: return proto::SETTINGS_VERSION;
    case 1: return SETTING_COUNT;
    case 2: return cfg::CHANNELS;
    case 3: return IMAGE_MAGIC;
    default: {
      uint8_t b[4];
      memcpy(b, &values[(k - HEADER) / 4], 4);
      return b[(k - HEADER) % 4];
    }
  }
}

// Reads the EEPROM image; on any defect loads defaults and returns false.
bool load() {
  uint8_t head[HEADER];
  platform::storage_read(EEPROM_BASE, head, HEADER);
  if (head[0] != proto::SETTINGS_VERSION || head[1] != SETTING_COUNT || head[2] != cfg::CHANNELS ||
      head[3] != IMAGE_MAGIC) {
    load_defaults();
    return false;
  }
  uint16_t crc = crc16::compute(head, HEADER);
  for (uint8_t s = 0; s < n_slots; ++s) {
    uint8_t b[4];
    platform::storage_read((uint16_t)(EEPROM_BASE + HEADER + 4u * s), b, 4);
    crc = crc16::compute(b, 4, crc);
    memcpy(&values[s], b, 4);
  }
  uint8_t c[2];
  platform::storage_read((uint16_t)(EEPROM_BASE + HEADER + 4u * n_slots), c, 2);
  bool ok = crc == (uint16_t)(c[0] | (c[1] << 8));
  for (uint8_t id = 0; ok && id < SETTING_COUNT; ++id) {
    uint8_t n = is_per_channel(id) ? cfg::CHANNELS : 1;
    for (uint8_t k = 0; k < n; ++k) ok = ok && in_range(id, values[base(id) + k]);
  }
  if (!ok) load_defaults();
  return ok;
}

// True while an EEPROM save is in progress.
bool saving() { return save_active; }

// Starts writing the image.
uint8_t save_begin() {
  if (save_active) return proto::Status::BUSY;
  uint16_t body = (uint16_t)(HEADER + 4u * n_slots);
  uint16_t crc = crc16::INIT;
  for (uint16_t k = 0; k < body; ++k) crc = crc16::update(crc, image_byte(k));
  save_crc = crc;
  save_pos = 0;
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
  return image_byte(k);
}

// Advances the save by at most one written byte; true once when finished.
bool save_step(uint32_t now_ticks, uint8_t* status) {
  if (!save_active) return false;
  uint16_t total = image_size();
  // Skip bytes that already hold the right value (reads are fast); write at most one, spaced WRITE_SPACING ticks.
  while (save_pos < total) {
    uint8_t want = save_byte(save_pos);
    uint8_t have;
    platform::storage_read((uint16_t)(EEPROM_BASE + save_pos), &have, 1);
    if (have == want) {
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
    platform::storage_write((uint16_t)(EEPROM_BASE + save_pos), &want, 1);
    last_write_tick = (uint8_t)now_ticks;
    wrote_once = true;
    return false;  // checked again on the next pass; a byte that does not stick is caught by the retry limit
  }
  save_active = false;
  // Verify the whole image by reading it back.
  *status = proto::Status::OK;
  for (uint16_t k = 0; k < total; ++k) {
    uint8_t have;
    platform::storage_read((uint16_t)(EEPROM_BASE + k), &have, 1);
    if (have != save_byte(k)) *status = proto::Status::EEPROM_ERROR;
  }
  return true;
}

}  // namespace settings
