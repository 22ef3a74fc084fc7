// SPDX-License-Identifier: Apache-2.0
// strain_board: the firmware of a lab's gage board for strainflow's
// `serial` driver (docs/serial-boards.md), for the planar two-link arm of
// pipeline_configs/serial_board.yaml: two quadrature encoders (the
// shoulder and the elbow) and 36 quarter-bridge gages read by nine
// ADS1256 24-bit ADCs, four differential inputs each, on one SPI bus.
// Board: a Teensy 4.x (USB serial at full speed; any Arduino with SPI and
// enough pins will do, slower). Libraries: SPI (the core's) and PJRC's
// Encoder. This file is not compiled in strainflow's build; it is what a
// lab flashes, and the driver's tests speak the same formats.
//
// WIRE_BINARY 0: one text line a scan, as Serial.println prints, after a
//   header line naming the columns (the driver maps them by name);
// WIRE_BINARY 1: one COBS frame a scan: counter, microseconds, 38 int32
//   samples (the encoders' radians in micro-radians: column_scale 1e-6),
//   CRC-32C. Losses then show as counter jumps, and the host measures the
//   board's clock against its own.
#include <Encoder.h>
#include <SPI.h>

#define WIRE_BINARY 0

constexpr int kAdcs = 9, kInputsPerAdc = 4;
constexpr int kCs[kAdcs] = {10, 9, 8, 7, 6, 5, 24, 25, 26};     // each ADS1256's chip select
constexpr int kDrdy[kAdcs] = {14, 15, 16, 17, 18, 19, 20, 21, 22};  // and its data-ready line
constexpr double kCountsPerRad = 4 * 2048 / (2 * PI);             // 2048-line encoders, x4 decoding
Encoder shoulder(2, 3), elbow(4, 5);

// The channels in the order the gages are wired: ADC a, input i is gage
// 4a+i; upper link first, then fore (robots/planar_two_link.yaml).
const char* const kGages[kAdcs * kInputsPerAdc] = {
    "upper_s1_g1", "upper_s1_g2", "upper_s1_g3", "upper_s1_g4", "upper_s2_g1", "upper_s2_g2", "upper_s2_g3",
    "upper_s2_g4", "upper_s3_g1", "upper_s3_g2", "upper_s3_g3", "upper_s3_g4", "upper_rp_e0", "upper_rp_e45",
    "upper_rp_e90", "upper_rn_e0", "upper_rn_e45", "upper_rn_e90", "fore_s1_g1", "fore_s1_g2", "fore_s1_g3",
    "fore_s1_g4",  "fore_s2_g1", "fore_s2_g2", "fore_s2_g3", "fore_s2_g4", "fore_s3_g1", "fore_s3_g2",
    "fore_s3_g3",  "fore_s3_g4", "fore_rp_e0", "fore_rp_e45", "fore_rp_e90", "fore_rn_e0", "fore_rn_e45",
    "fore_rn_e90"};

// ---- ADS1256 (datasheet SBAS288: commands, registers, timing) ----------
const SPISettings kSpi(1920000, MSBFIRST, SPI_MODE1);  // SCLK <= fCLKIN / 4
enum : uint8_t { kWakeup = 0x00, kRdata = 0x01, kWreg = 0x50, kSelfcal = 0xF0, kSync = 0xFC, kReset = 0xFE };
enum : uint8_t { kRegStatus = 0x00, kRegMux = 0x01, kRegAdcon = 0x02, kRegDrate = 0x03 };

void wait_ready(int a) {
  while (digitalRead(kDrdy[a]) == HIGH) {
  }
}
void write_reg(int a, uint8_t reg, uint8_t value) {
  SPI.transfer(kWreg | reg);
  SPI.transfer(0);  // one register
  SPI.transfer(value);
}
void setup_adc(int a) {
  pinMode(kCs[a], OUTPUT);
  pinMode(kDrdy[a], INPUT);
  SPI.beginTransaction(kSpi);
  digitalWrite(kCs[a], LOW);
  SPI.transfer(kReset);
  delay(5);
  wait_ready(a);
  write_reg(a, kRegStatus, 0x06);  // auto-calibration on, input buffer on
  write_reg(a, kRegAdcon, 0x06);   // clock out off, PGA 64: +-2 VREF / 64 = +-78 mV
  write_reg(a, kRegDrate, 0xF0);   // 30 kSPS: four inputs in about 0.5 ms
  write_reg(a, kRegMux, 0x01);     // input 0: AIN0 - AIN1
  SPI.transfer(kSelfcal);
  wait_ready(a);
  digitalWrite(kCs[a], HIGH);
  SPI.endTransaction();
}
// Reads the conversion of the input selected before, and selects `next`
// (the datasheet's multiplexer cycling: MUX, SYNC, WAKEUP, RDATA).
int32_t read_and_select(int a, int next) {
  SPI.beginTransaction(kSpi);
  digitalWrite(kCs[a], LOW);
  wait_ready(a);
  write_reg(a, kRegMux, static_cast<uint8_t>((2 * next) << 4 | (2 * next + 1)));
  SPI.transfer(kSync);
  delayMicroseconds(4);  // t11: 24 clock periods
  SPI.transfer(kWakeup);
  SPI.transfer(kRdata);
  delayMicroseconds(7);  // t6: 50 clock periods
  uint32_t v = static_cast<uint32_t>(SPI.transfer(0)) << 16;
  v |= static_cast<uint32_t>(SPI.transfer(0)) << 8;
  v |= SPI.transfer(0);
  digitalWrite(kCs[a], HIGH);
  SPI.endTransaction();
  return static_cast<int32_t>(v << 8) >> 8;  // sign-extend the 24 bits
}

// ---- the wire -------------------------------------------------------------
uint32_t crc32c(const uint8_t* p, size_t n) {  // Castagnoli, reflected: check value 0xE3069283
  uint32_t c = 0xFFFFFFFFu;
  while (n--) {
    c ^= *p++;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
  }
  return ~c;
}
size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i]) out[o++] = in[i], ++code;
    if (!in[i] || code == 0xFF) {
      out[code_at] = code;
      code = 1;
      code_at = o;
      if (!in[i] || i + 1 < n) ++o;
    }
  }
  if (code_at < o) out[code_at] = code;
  return o;
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(v >> (8 * k));
}

constexpr int kColumns = 2 + kAdcs * kInputsPerAdc;
int32_t samples[kColumns];
uint32_t counter = 0;

void setup() {
  Serial.begin(115200);  // USB CDC: the rate is ignored, the bus runs at full speed
  SPI.begin();
  for (int a = 0; a < kAdcs; ++a) setup_adc(a);
#if !WIRE_BINARY
  Serial.print("shoulder,elbow");
  for (const char* g : kGages) {
    Serial.print(',');
    Serial.print(g);
  }
  Serial.println();
#endif
}

void loop() {
  const uint32_t t_us = micros();
  // Each ADC's input i, then i + 1: the four inputs of all nine in turn.
  for (int i = 0; i < kInputsPerAdc; ++i)
    for (int a = 0; a < kAdcs; ++a) samples[2 + a * kInputsPerAdc + i] = read_and_select(a, (i + 1) % kInputsPerAdc);
#if WIRE_BINARY
  samples[0] = static_cast<int32_t>(shoulder.read() / kCountsPerRad * 1e6);
  samples[1] = static_cast<int32_t>(elbow.read() / kCountsPerRad * 1e6);
  static uint8_t frame[12 + 4 * kColumns + 4], wire[sizeof frame + sizeof frame / 254 + 2];
  frame[0] = 1;  // version
  frame[1] = 2;  // int32 samples
  frame[2] = kColumns;
  frame[3] = 0;
  put_u32(frame + 4, counter++);
  put_u32(frame + 8, t_us);
  for (int c = 0; c < kColumns; ++c) put_u32(frame + 12 + 4 * c, static_cast<uint32_t>(samples[c]));
  put_u32(frame + sizeof frame - 4, crc32c(frame, sizeof frame - 4));
  const size_t n = cobs_encode(frame, sizeof frame, wire);
  wire[n] = 0;  // the delimiter
  Serial.write(wire, n + 1);
#else
  Serial.print(shoulder.read() / kCountsPerRad, 6);
  Serial.print(',');
  Serial.print(elbow.read() / kCountsPerRad, 6);
  for (int c = 2; c < kColumns; ++c) {
    Serial.print(',');
    Serial.print(samples[c]);
  }
  Serial.println();
  (void)t_us;
#endif
}
