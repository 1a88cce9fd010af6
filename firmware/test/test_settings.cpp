// Settings: defaults, EEPROM image with version + CRC, corruption handling, incremental save, slot layout.
#include <math.h>
#include <string.h>

#include "check.h"
#include "config.h"
#include "crc16.h"
#include "generated/protocol.h"
#include "host_link.h"
#include "safety.h"
#include "settings.h"
#include "test_platform.h"

using namespace proto;
using host::Bytes;

// Number of slots the schema needs.
static unsigned schema_slots() {
  unsigned n = 0;
  for (uint8_t id = 0; id < SETTING_COUNT; ++id) n += SETTING_TABLE[id].per_channel ? cfg::CHANNELS : 1;
  return n;
}

TEST(settings_layout_matches_schema) {
  CHECK(settings::slots() == schema_slots());
  CHECK(settings::slots() <= settings::MAX_SLOTS);
  unsigned per = 0;
  for (uint8_t id = 0; id < SETTING_COUNT; ++id) per += SETTING_TABLE[id].per_channel;
  CHECK(per == settings::PER_CHANNEL && SETTING_COUNT - per == settings::GLOBAL);
  CHECK(settings::image_size() == 6 + 4 * schema_slots() + 2);
}

TEST(settings_defaults_on_blank_eeprom) {
  CHECK(safety::faults() & (1 << Fault::SETTINGS_DEFAULTED));
  for (uint8_t id = 0; id < SETTING_COUNT; ++id)
    CHECK(settings::get(id, 0) == SETTING_TABLE[id].def);
  CHECK(!safety::latched());  // informational
}

// Saves through the protocol and returns the ACK status.
static uint8_t save() { return host::command(MSG_SAVE_SETTINGS, {}, nullptr, 3000); }

TEST(settings_save_load_crc) {
  CHECK(host::set_setting(Setting::KP, 2, 3e-5f) == Status::OK);
  CHECK(host::set_setting(Setting::LINK_TIMEOUT, 0xFF, 1.5f) == Status::OK);
  CHECK(host::set_setting(Setting::CAL_OFFSET, 0xFF, -1234.0f) == Status::OK);
  CHECK(save() == Status::OK);
  // Writes were spaced >= 4 ticks apart (EEPROM write time 3.4 ms: the AVR never waits).
  bool spaced = true;
  for (size_t i = 1; i < sim::eeprom_write_ticks.size(); ++i)
    spaced = spaced && sim::eeprom_write_ticks[i] - sim::eeprom_write_ticks[i - 1] >= settings::WRITE_SPACING;
  CHECK(spaced);
  note("bytes_written_first_save", sim::eeprom_writes);
  // The image: header, values, CRC-16 over everything before it.
  uint16_t n = settings::image_size();
  // The first save is generation 1, in slot 1.
  const uint8_t* img = sim::eeprom + settings::SLOT_BYTES;
  CHECK(settings::image_generation() == 1);
  CHECK(img[0] == settings::IMAGE_MAGIC && img[1] == SETTINGS_VERSION && img[2] == SETTING_COUNT &&
        img[3] == cfg::CHANNELS && img[4] == 1 && img[5] == 0);
  uint16_t crc = crc16::compute(img, (uint16_t)(n - 2));
  CHECK(crc == (uint16_t)(img[n - 2] | (img[n - 1] << 8)));
  CHECK(crc == host::ref_crc(Bytes(img, img + n - 2)));
  // Reboot: values come back, no SETTINGS_DEFAULTED.
  sim::reset(false);
  sim::boot();
  CHECK(!(safety::faults() & (1 << Fault::SETTINGS_DEFAULTED)));
  CHECK(settings::get(Setting::KP, 2) == 3e-5f && settings::get(Setting::KP, 1) == 2e-5f);
  CHECK(settings::get(Setting::LINK_TIMEOUT) == 1.5f && settings::get(Setting::CAL_OFFSET, 3) == -1234.0f);
  // Saving again unchanged writes nothing.
  uint32_t w = sim::eeprom_writes;
  CHECK(save() == Status::OK);
  CHECK(sim::eeprom_writes == w);
  // A changed value goes to the other slot (the first time a whole image), the previous image stays.
  CHECK(host::set_setting(Setting::KI, 0, 3e-4f) == Status::OK);
  CHECK(save() == Status::OK);
  CHECK(settings::image_generation() == 2);
  const uint16_t ki = (uint16_t)(6 + 4 * (Setting::KI * cfg::CHANNELS));
  CHECK(memcmp(sim::eeprom + ki, sim::eeprom + settings::SLOT_BYTES + ki, 4) != 0);
  // Once both slots hold an image, one changed value writes its bytes, the generation, the CRC and the magic twice.
  w = sim::eeprom_writes;
  CHECK(host::set_setting(Setting::KI, 0, 4e-4f) == Status::OK);
  CHECK(save() == Status::OK);
  CHECK(settings::image_generation() == 3);
  CHECK_MSG(sim::eeprom_writes - w <= 10, "writes=%u", (unsigned)(sim::eeprom_writes - w));
  sim::reset(false);
  sim::boot();
  CHECK(settings::image_generation() == 3 && settings::get(Setting::KI, 0) == 4e-4f);
}

TEST(settings_corruption_defaults) {
  uint8_t* img = sim::eeprom + settings::SLOT_BYTES;  // a first save goes to slot 1 (generation 1)
  CHECK(host::set_setting(Setting::KP, 0, 4e-5f) == Status::OK);
  CHECK(save() == Status::OK);
  img[20] ^= 0x01;  // one bit of one value
  sim::reset(false);
  sim::boot();
  CHECK(safety::faults() & (1 << Fault::SETTINGS_DEFAULTED));
  CHECK(settings::get(Setting::KP, 0) == 2e-5f && settings::image_generation() == 0);
  // Wrong version byte.
  CHECK(host::set_setting(Setting::KP, 0, 4e-5f) == Status::OK);
  CHECK(save() == Status::OK);
  img[1] = SETTINGS_VERSION + 1;
  sim::reset(false);
  sim::boot();
  CHECK((safety::faults() & (1 << Fault::SETTINGS_DEFAULTED)) && settings::get(Setting::KP, 0) == 2e-5f);
  // A value out of range with a valid CRC (e.g. written by an older schema) also loads defaults.
  CHECK(save() == Status::OK);
  float bad = 99.0f;
  uint16_t off = 6 + 4 * 0;  // sensor_zero of channel 0 (max 0.5)
  memcpy(&img[off], &bad, 4);
  uint16_t n = settings::image_size();
  uint16_t crc = crc16::compute(img, (uint16_t)(n - 2));
  img[n - 2] = (uint8_t)crc;
  img[n - 1] = (uint8_t)(crc >> 8);
  sim::reset(false);
  sim::boot();
  CHECK((safety::faults() & (1 << Fault::SETTINGS_DEFAULTED)) && settings::get(Setting::SENSOR_ZERO, 0) == 0.04f);
}

TEST(settings_two_slots_newest_valid_wins) {
  CHECK(host::set_setting(Setting::KP, 0, 4e-5f) == Status::OK);
  CHECK(save() == Status::OK);  // generation 1, slot 1
  CHECK(host::set_setting(Setting::KP, 0, 5e-5f) == Status::OK);
  CHECK(save() == Status::OK);  // generation 2, slot 0
  sim::reset(false);
  sim::boot();
  CHECK(settings::image_generation() == 2 && settings::get(Setting::KP, 0) == 5e-5f);
  sim::eeprom[20] ^= 0x01;  // the newest slot damaged: the previous image is loaded, no defaults
  sim::reset(false);
  sim::boot();
  CHECK(!(safety::faults() & (1 << Fault::SETTINGS_DEFAULTED)));
  CHECK(settings::image_generation() == 1 && settings::get(Setting::KP, 0) == 4e-5f);
  // The next save overwrites the damaged slot (generation 2 again), never the one in use.
  CHECK(host::set_setting(Setting::KP, 0, 6e-5f) == Status::OK);
  CHECK(save() == Status::OK);
  sim::reset(false);
  sim::boot();
  CHECK(settings::image_generation() == 2 && settings::get(Setting::KP, 0) == 6e-5f);
  // A save cut short leaves the slot it wrote invalid: the magic is cleared by its first write.
  CHECK(host::set_setting(Setting::KP, 0, 7e-5f) == Status::OK);
  host::send(MSG_SAVE_SETTINGS, {});
  sim::run(12);
  CHECK(settings::saving());
  sim::reset(false);
  sim::boot();
  CHECK(settings::image_generation() == 2 && settings::get(Setting::KP, 0) == 6e-5f);
}

TEST(settings_busy_while_saving_and_reset) {
  CHECK(host::set_setting(Setting::KP, 0, 4e-5f) == Status::OK);
  host::send(MSG_SAVE_SETTINGS, {});
  sim::run(3);
  CHECK(settings::saving());
  CHECK(host::set_setting(Setting::KP, 0, 5e-5f) == Status::BUSY);
  CHECK(host::command(MSG_RESET_SETTINGS, {}) == Status::BUSY);
  sim::run(2000);
  CHECK(!settings::saving());
  CHECK(host::command(MSG_RESET_SETTINGS, {}) == Status::OK);
  CHECK(settings::get(Setting::KP, 0) == 2e-5f);
  CHECK(fabs(host::get_setting(Setting::PWM_HZ, 0xFF) - 20.0f) < 1e-6f);
  CHECK(host::get_setting(Setting::PWM_HZ, 0) != host::get_setting(Setting::PWM_HZ, 0));  // NaN: BAD_CHANNEL
}
