/* tests/test_hal_mpu6000.c - MPU-6000 driver (hal/stm32f4/mpu6000.c) against a fake chip on a fake SPI bus.
 *
 * The fake implements the register file and SPI protocol of the MPU-6000
 * register map (RM-MPU-6000A rev 4.2): first byte = address with bit 7 set
 * for a read, the address auto-increments over a burst, DEVICE_RESET puts
 * PWR_MGMT_1 back to 0x40 (sleep) and WHO_AM_I reads 0x68. It records the
 * bus speed of every write and the delays. INT_STATUS (0x3A) bit 0 DATA_RDY
 * is set when the chip has a new sample and cleared by any read when
 * INT_PIN_CFG.INT_RD_CLEAR is set (section 4.16/4.18). MPU-6500-family parts
 * answer WHO_AM_I 0x70 (MPU-6500), 0x71 (MPU-9250), 0x73 (MPU-9255), 0x12
 * (ICM-20602), 0xAF (ICM-20608-G); 0xEA (ICM-20948) has another register map
 * and is refused. Gyro start-up from sleep 30 ms. Truths: section 4.28's SPI reset
 * sequence with 100 ms waits; 1 MHz SPI for all register writes; sensor
 * scales 16.4 LSB/(deg/s) at +-2000 deg/s, 4096 LSB/g at +-8 g,
 * T = raw/340 + 36.53 C; the board rotation CW180 (x, y negated). */
#include "hal/stm32f4/mpu6000.c"
#include "tests/harness.h"

static uint8_t g_regs[128];
static bool g_fast;
static int g_fast_writes;       /* register writes done at the fast (> 1 MHz) speed */
static int g_writes;
static uint8_t g_write_log[64][2];
static uint32_t g_delay_total_us;
static uint32_t g_delay_after_reset_us, g_delay_after_spr_us;
static int g_last_write_reg;
static bool g_absent;           /* MISO floating high: every byte reads 0xFF */
static bool g_sticky_bad;       /* GYRO_CONFIG ignores writes */
static uint8_t g_whoami = MPU_WHO_AM_I_VALUE;
static int g_deaf_transfers;    /* the chip ignores this many first transfers (still in its power-on reset) */
static uint32_t g_delay_after_wake_us;

static void chip_reset(void)
{
    memset(g_regs, 0, sizeof g_regs);
    g_regs[MPU_PWR_MGMT_1] = 0x40;
    g_regs[MPU_WHO_AM_I] = g_whoami;
}

static void fake_init(void)
{
    g_whoami = MPU_WHO_AM_I_VALUE;
    chip_reset();
    g_fast = false;
    g_fast_writes = g_writes = 0;
    g_delay_total_us = g_delay_after_reset_us = g_delay_after_spr_us = 0;
    g_last_write_reg = -1;
    g_absent = g_sticky_bad = false;
    g_deaf_transfers = 0;
    g_delay_after_wake_us = 0;
}

void hal_delay_us(uint32_t us)
{
    g_delay_total_us += us;
    if (g_last_write_reg == MPU_PWR_MGMT_1 && g_writes == 1) g_delay_after_reset_us += us;
    if (g_last_write_reg == MPU_SIGNAL_PATH_RESET) g_delay_after_spr_us += us;
    if (g_last_write_reg == MPU_INT_ENABLE) g_delay_after_wake_us += us;
}

void stm32_spi_dev_set_fast(stm32_spi_dev_t *d, bool fast)
{
    (void)d;
    g_fast = fast;
}

int stm32_spi_dev_transfer(stm32_spi_dev_t *d, const uint8_t *tx, uint8_t *rx, size_t n)
{
    (void)d;
    if (n == 0) return HAL_OK;
    uint8_t addr = tx[0] & 0x7Fu;
    bool read = (tx[0] & 0x80u) != 0;
    if (rx) rx[0] = g_absent ? 0xFF : 0x00;
    if (g_deaf_transfers > 0) {  /* not answering yet: reads 0x00, writes lost */
        g_deaf_transfers--;
        for (size_t i = 1; rx && i < n; i++) rx[i] = 0x00;
        return HAL_OK;
    }
    for (size_t i = 1; i < n; i++) {
        uint8_t a = (uint8_t)((addr + i - 1) & 0x7Fu);
        if (read) {
            if (rx) rx[i] = g_absent ? 0xFF : g_regs[a];
        } else {
            g_writes++;
            if (g_fast) g_fast_writes++;
            if (g_writes <= 64) {
                g_write_log[g_writes - 1][0] = a;
                g_write_log[g_writes - 1][1] = tx[i];
            }
            g_last_write_reg = a;
            if (a == MPU_PWR_MGMT_1 && (tx[i] & MPU_PWR1_DEVICE_RESET)) {
                chip_reset();
            } else if (a == MPU_SIGNAL_PATH_RESET) {
                /* self-clearing */
            } else if (!(g_sticky_bad && a == MPU_GYRO_CONFIG)) {
                g_regs[a] = tx[i];
            }
        }
    }
    /* INT_RD_CLEAR: any read clears the status; else reading INT_STATUS does */
    if (read && ((g_regs[MPU_INT_PIN_CFG] & MPU_INT_RD_CLEAR) || (addr <= MPU_INT_STATUS && addr + n - 1 > MPU_INT_STATUS)))
        g_regs[MPU_INT_STATUS] = 0;
    return HAL_OK;
}

static void new_sample(void) { g_regs[MPU_INT_STATUS] |= MPU_INT_DATA_RDY; }

static const int8_t kIdentity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
static const int8_t kCw180[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};

TEST(init_follows_the_spi_reset_sequence)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK, "init");
    CHECK(g_write_log[0][0] == MPU_PWR_MGMT_1 && g_write_log[0][1] == 0x80, "first: DEVICE_RESET");
    CHECK(g_write_log[1][0] == MPU_SIGNAL_PATH_RESET && g_write_log[1][1] == 0x07, "then: SIGNAL_PATH_RESET all");
    CHECK(g_delay_after_reset_us >= 100000 && g_delay_after_spr_us >= 100000, "100 ms after each (%u, %u)",
          g_delay_after_reset_us, g_delay_after_spr_us);
    CHECK(g_fast_writes == 0, "%d register writes above 1 MHz", g_fast_writes);
    CHECK(g_fast, "fast SPI afterwards for sensor reads");
    CHECK(g_regs[MPU_PWR_MGMT_1] == 0x03, "awake, PLL with Z gyro (0x%02X)", g_regs[MPU_PWR_MGMT_1]);
    CHECK(g_regs[MPU_USER_CTRL] == 0x10, "I2C interface off");
    CHECK(g_regs[MPU_GYRO_CONFIG] == 0x18 && g_regs[MPU_ACCEL_CONFIG] == 0x10, "FS_SEL 3, AFS_SEL 2");
    CHECK(g_regs[MPU_CONFIG] == 0x01 && g_regs[MPU_SMPLRT_DIV] == 0x00, "DLPF 188 Hz, 1 kHz");
    CHECK(g_regs[MPU_INT_ENABLE] == 0x01 && g_regs[MPU_INT_PIN_CFG] == 0x10, "data-ready interrupt");
}

TEST(absent_or_wrong_chip)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    g_absent = true;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_ERR_NODEV, "nothing on the bus");
    hal_imu_sample_t s;
    CHECK(mpu6000_read(&m, &s) == HAL_ERR_NODEV, "no reads after a failed init");
    fake_init();
    g_whoami = 0xEA;  /* an ICM-20948: another register map */
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_ERR_NODEV, "another chip");
    CHECK(g_regs[MPU_GYRO_CONFIG] == 0, "and it is left unconfigured");
    fake_init();
    g_sticky_bad = true;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_ERR_IO, "a configuration write that does not stick");
}

static void put16(uint8_t reg, int16_t v)
{
    g_regs[reg] = (uint8_t)((uint16_t)v >> 8);
    g_regs[reg + 1] = (uint8_t)v;
}

TEST(sample_scaling_by_hand)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK, "init");
    put16(0x3B, 0);      /* accel x */
    put16(0x3D, -2048);  /* accel y: -0.5 g */
    put16(0x3F, 4096);   /* accel z: +1 g */
    put16(0x41, -340);   /* temp: 36.53 - 1 */
    put16(0x43, 164);    /* gyro x: 10 deg/s */
    put16(0x45, -1640);  /* gyro y: -100 deg/s */
    put16(0x47, 32767);  /* gyro z: full scale, 1997.99 deg/s */
    hal_imu_sample_t s;
    new_sample();
    CHECK(mpu6000_read(&m, &s) == HAL_OK, "read");
    CHECK_NEAR(s.accel_m_s2[0], 0.0, 1e-6);
    CHECK_NEAR(s.accel_m_s2[1], -0.5 * 9.80665, 1e-5);
    CHECK_NEAR(s.accel_m_s2[2], 9.80665, 1e-5);
    CHECK_NEAR(s.temp_c, 35.53, 1e-4);
    CHECK_NEAR(s.gyro_rad_s[0], 10.0 * 3.14159265358979 / 180.0, 1e-6);
    CHECK_NEAR(s.gyro_rad_s[1], -100.0 * 3.14159265358979 / 180.0, 1e-5);
    CHECK_NEAR(s.gyro_rad_s[2], 32767.0 / 16.4 * 3.14159265358979 / 180.0, 1e-4);
}

TEST(board_rotation_cw180)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kCw180) == HAL_OK, "init");
    put16(0x3B, 4096);  /* +1 g on the chip's x */
    put16(0x3F, 4096);
    put16(0x43, 164);   /* +10 deg/s about the chip's x */
    put16(0x45, 328);
    put16(0x47, 492);
    hal_imu_sample_t s;
    new_sample();
    CHECK(mpu6000_read(&m, &s) == HAL_OK, "read");
    CHECK_NEAR(s.accel_m_s2[0], -9.80665, 1e-5);
    CHECK_NEAR(s.accel_m_s2[2], 9.80665, 1e-5);
    CHECK_NEAR(s.gyro_rad_s[0], -10.0 * 3.14159265358979 / 180.0, 1e-6);
    CHECK_NEAR(s.gyro_rad_s[1], -20.0 * 3.14159265358979 / 180.0, 1e-6);
    CHECK_NEAR(s.gyro_rad_s[2], 30.0 * 3.14159265358979 / 180.0, 1e-6);
}

TEST(stuck_bus_is_an_error_not_a_sample)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK, "init");
    hal_imu_sample_t s;
    memset(&g_regs[0x3B], 0x00, 14);
    new_sample();
    CHECK(mpu6000_read(&m, &s) == HAL_ERR_IO, "all zero data with DATA_RDY (MISO stuck low mid-frame)");
    g_absent = true;
    CHECK(mpu6000_read(&m, &s) == HAL_ERR_IO, "all 0xFF (chip gone)");
}

TEST(no_new_data_is_not_a_sample)
{
    fake_init();
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK, "init");
    put16(0x3F, 4096);
    hal_imu_sample_t s;
    memset(&s, 0, sizeof s);
    CHECK(mpu6000_read(&m, &s) == HAL_ERR_NODATA, "DATA_RDY clear: no data");
    CHECK(s.accel_m_s2[2] == 0.0f, "and the sample is not touched");
    new_sample();
    CHECK(mpu6000_read(&m, &s) == HAL_OK && s.accel_m_s2[2] > 9.8f, "a new sample");
    CHECK(mpu6000_read(&m, &s) == HAL_ERR_NODATA, "the same sample is not read twice");
    new_sample();
    CHECK(mpu6000_read(&m, &s) == HAL_OK, "the next one");
}

TEST(mpu6500_family_and_bring_up_retries)
{
    const uint8_t family[] = {0x70, 0x71, 0x73, 0x12, 0xAF};
    for (size_t i = 0; i < sizeof family; i++) {
        fake_init();
        g_whoami = family[i];
        chip_reset();
        mpu6000_t m;
        stm32_spi_dev_t dev;
        CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK && m.who == family[i], "WHO_AM_I 0x%02X accepted", family[i]);
        CHECK(g_regs[MPU_GYRO_CONFIG] == 0x18 && g_regs[MPU_ACCEL_CONFIG] == 0x10, "and configured the same");
    }
    fake_init();
    g_deaf_transfers = 3;  /* the first attempt (reset, path reset, WHO_AM_I) falls into the chip's power-on reset */
    mpu6000_t m;
    stm32_spi_dev_t dev;
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_OK, "found on the second attempt");
    CHECK(g_delay_after_wake_us >= 30000, "30 ms gyro start-up after the wake-up (%u us)", g_delay_after_wake_us);
    fake_init();
    g_deaf_transfers = 9;  /* three attempts of three transfers */
    CHECK(mpu6000_init(&m, &dev, kIdentity) == HAL_ERR_NODEV, "gives up after 3 attempts");
}

int main(void)
{
    RUN(no_new_data_is_not_a_sample);
    RUN(mpu6500_family_and_bring_up_retries);
    RUN(init_follows_the_spi_reset_sequence);
    RUN(absent_or_wrong_chip);
    RUN(sample_scaling_by_hand);
    RUN(board_rotation_cw180);
    RUN(stuck_bus_is_an_error_not_a_sample);
    TEST_MAIN_END();
}
