/* hal/stm32f4/mpu6000.c - MPU-6000 bring-up and sample read (RM-MPU-6000A rev 4.2). */
#include "hal/stm32f4/mpu6000.h"

#include <string.h>

/* LSB scales (register map sections 4.19 and 4.17, 4.18 for temperature). */
#define GYRO_RAD_S_PER_LSB (3.14159265358979f / 180.0f / 16.4f)
#define ACCEL_M_S2_PER_LSB (9.80665f / 4096.0f)
#define TEMP_C_PER_LSB (1.0f / 340.0f)
#define TEMP_C_OFFSET 36.53f

static int reg_write(mpu6000_t *m, uint8_t reg, uint8_t val)
{
    uint8_t tx[2] = {(uint8_t)(reg & 0x7Fu), val};
    return stm32_spi_dev_transfer(m->dev, tx, NULL, 2);
}

static int reg_read(mpu6000_t *m, uint8_t reg, uint8_t *out, size_t n)
{
    uint8_t tx[16], rx[16];
    if (n > sizeof tx - 1) return HAL_ERR_ARG;
    memset(tx, 0xFF, n + 1);
    tx[0] = (uint8_t)(reg | MPU_READ);
    int rc = stm32_spi_dev_transfer(m->dev, tx, rx, n + 1);
    if (rc) return rc;
    memcpy(out, rx + 1, n);
    return HAL_OK;
}

/* Write and read back (configuration registers). */
static int reg_write_check(mpu6000_t *m, uint8_t reg, uint8_t val)
{
    uint8_t got = 0;
    int rc = reg_write(m, reg, val);
    if (rc) return rc;
    rc = reg_read(m, reg, &got, 1);
    if (rc) return rc;
    return got == val ? HAL_OK : HAL_ERR_IO;
}

static bool who_known(uint8_t who)
{
    static const uint8_t kFamily[] = MPU_WHO_AM_I_6500_FAMILY;
    if (who == MPU_WHO_AM_I_VALUE) return true;
    for (size_t i = 0; i < sizeof kFamily; i++)
        if (who == kFamily[i]) return true;
    return false;
}

/* SPI reset sequence of register map section 4.28, then WHO_AM_I: 0 and *who, or an error */
static int reset_and_identify(mpu6000_t *m, uint8_t *who)
{
    int rc = reg_write(m, MPU_PWR_MGMT_1, MPU_PWR1_DEVICE_RESET);
    if (rc) return rc;
    hal_delay_us(MPU_RESET_DELAY_US);
    rc = reg_write(m, MPU_SIGNAL_PATH_RESET, MPU_SPR_ALL);
    if (rc) return rc;
    hal_delay_us(MPU_RESET_DELAY_US);
    rc = reg_read(m, MPU_WHO_AM_I, who, 1);
    if (rc) return rc;
    return who_known(*who) ? HAL_OK : HAL_ERR_NODEV;
}

int mpu6000_init(mpu6000_t *m, stm32_spi_dev_t *dev, const int8_t rot[9])
{
    memset(m, 0, sizeof *m);
    m->dev = dev;
    memcpy(m->rot, rot, sizeof m->rot);
    stm32_spi_dev_set_fast(dev, false);

    uint8_t who = 0;
    int rc = HAL_ERR_NODEV;
    for (int attempt = 0; attempt < MPU_INIT_ATTEMPTS && rc != HAL_OK; attempt++) {
        if (attempt) hal_delay_us(MPU_RETRY_DELAY_US);
        rc = reset_and_identify(m, &who);
    }
    if (rc) return rc;
    m->who = who;

    static const uint8_t kConfig[][2] = {
        {MPU_PWR_MGMT_1, MPU_PWR1_CLKSEL_PLL_GZ},  /* wake up (clears SLEEP), PLL clock */
        {MPU_USER_CTRL, MPU_USER_I2C_IF_DIS},
        {MPU_PWR_MGMT_2, 0x00},                    /* all axes on */
        {MPU_SMPLRT_DIV, 0x00},                    /* 1 kHz / (1 + 0) */
        {MPU_CONFIG, MPU_CONFIG_DLPF_188HZ},
        {MPU_GYRO_CONFIG, MPU_GYRO_FS_2000},
        {MPU_ACCEL_CONFIG, MPU_ACCEL_FS_8G},
        {MPU_INT_PIN_CFG, MPU_INT_RD_CLEAR},
        {MPU_INT_ENABLE, MPU_INT_DATA_RDY_EN},
    };
    for (size_t i = 0; i < sizeof kConfig / sizeof kConfig[0]; i++) {
        rc = reg_write_check(m, kConfig[i][0], kConfig[i][1]);
        if (rc) return rc;
    }
    hal_delay_us(MPU_WAKE_DELAY_US);  /* the gyro settles before the first sample counts */
    stm32_spi_dev_set_fast(dev, true);
    m->ok = true;
    return HAL_OK;
}

static int16_t be16(const uint8_t *p)
{
    return (int16_t)(uint16_t)((p[0] << 8) | p[1]);
}

static void rotate(const int8_t r[9], const float in[3], float out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = (float)r[3 * i] * in[0] + (float)r[3 * i + 1] * in[1] + (float)r[3 * i + 2] * in[2];
}

int mpu6000_read(mpu6000_t *m, hal_imu_sample_t *s)
{
    if (!m->ok) return HAL_ERR_NODEV;
    uint8_t st[15];  /* INT_STATUS (0x3A), then the 14 sample bytes from 0x3B */
    int rc = reg_read(m, MPU_INT_STATUS, st, sizeof st);
    if (rc) return rc;
    const uint8_t *b = st + 1;
    if (st[0] == 0xFF && b[0] == 0xFF && b[13] == 0xFF) return HAL_ERR_IO;  /* MISO floating high: chip gone */
    if (!(st[0] & MPU_INT_DATA_RDY)) return HAL_ERR_NODATA;  /* no new sample: do not re-read the old one */
    /* a bus stuck at 0 or 1 (device gone) reads all 0x00 or all 0xFF; a live
     * accelerometer under gravity never does */
    bool all00 = true, allff = true;
    for (size_t i = 0; i < 14; i++) {
        all00 = all00 && b[i] == 0x00;
        allff = allff && b[i] == 0xFF;
    }
    if (all00 || allff) return HAL_ERR_IO;
    float acc[3], gyr[3];
    for (int i = 0; i < 3; i++) {
        acc[i] = (float)be16(b + 2 * i) * ACCEL_M_S2_PER_LSB;
        gyr[i] = (float)be16(b + 8 + 2 * i) * GYRO_RAD_S_PER_LSB;
    }
    rotate(m->rot, acc, s->accel_m_s2);
    rotate(m->rot, gyr, s->gyro_rad_s);
    s->temp_c = (float)be16(b + 6) * TEMP_C_PER_LSB + TEMP_C_OFFSET;
    return HAL_OK;
}
