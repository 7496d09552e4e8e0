/* hal/stm32f4/mpu6000.h - InvenSense MPU-6000 gyro + accelerometer over SPI.
 *
 * Register numbers and values from the MPU-6000/6050 Register Map and
 * Descriptions (RM-MPU-6000A, rev. 4.2). Runs at 1 kHz output rate with the
 * 188 Hz DLPF, +-2000 deg/s and +-8 g. Uses stm32_spi_dev_transfer(),
 * stm32_spi_dev_set_fast() and hal_delay_us(): a host test supplies fakes of all three. */
#ifndef HAL_STM32F4_MPU6000_H
#define HAL_STM32F4_MPU6000_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/include/hal.h"
#include "hal/stm32f4/spi.h"

#define MPU_SMPLRT_DIV 0x19
#define MPU_CONFIG 0x1A
#define MPU_GYRO_CONFIG 0x1B
#define MPU_ACCEL_CONFIG 0x1C
#define MPU_INT_PIN_CFG 0x37
#define MPU_INT_ENABLE 0x38
#define MPU_INT_STATUS 0x3A
#define MPU_ACCEL_XOUT_H 0x3B   /* 14 bytes: accel xyz, temp, gyro xyz, big-endian int16 */
#define MPU_SIGNAL_PATH_RESET 0x68
#define MPU_USER_CTRL 0x6A
#define MPU_PWR_MGMT_1 0x6B
#define MPU_PWR_MGMT_2 0x6C
#define MPU_WHO_AM_I 0x75
#define MPU_READ 0x80           /* SPI: bit 7 of the first byte set = read */

#define MPU_WHO_AM_I_VALUE 0x68          /* MPU-6000 */
/* The MPU-6500 family keeps these registers, scales and the SPI protocol: MPU-6500
 * 0x70, MPU-9250 0x71, MPU-9255 0x73, ICM-20602 0x12, ICM-20608-G 0xAF (their
 * datasheets; boards sold as "Omnibus F4" carry an MPU-6000 or one of these). */
#define MPU_WHO_AM_I_6500_FAMILY {0x70, 0x71, 0x73, 0x12, 0xAF}
#define MPU_INT_DATA_RDY 0x01           /* INT_STATUS bit 0: a new sample since the last read */
#define MPU_PWR1_DEVICE_RESET 0x80
#define MPU_PWR1_CLKSEL_PLL_GZ 0x03     /* PLL with Z gyro reference */
#define MPU_SPR_ALL 0x07                /* GYRO_RESET | ACCEL_RESET | TEMP_RESET */
#define MPU_USER_I2C_IF_DIS 0x10        /* SPI only */
#define MPU_CONFIG_DLPF_188HZ 0x01      /* gyro 188 Hz, 1 kHz internal rate */
#define MPU_GYRO_FS_2000 0x18           /* FS_SEL = 3: 16.4 LSB/(deg/s) */
#define MPU_ACCEL_FS_8G 0x10            /* AFS_SEL = 2: 4096 LSB/g */
#define MPU_INT_RD_CLEAR 0x10
#define MPU_INT_DATA_RDY_EN 0x01

#define MPU_SPI_SLOW_HZ 1000000u        /* all registers: <= 1 MHz */
#define MPU_SPI_FAST_HZ 20000000u       /* sensor and interrupt registers only: <= 20 MHz */
#define MPU_RESET_DELAY_US 100000u      /* after DEVICE_RESET and after SIGNAL_PATH_RESET */
#define MPU_WAKE_DELAY_US 30000u        /* gyro start-up time out of sleep (product spec: 30 ms typ) */
#define MPU_RETRY_DELAY_US 15000u       /* between bring-up attempts */
#define MPU_INIT_ATTEMPTS 3             /* a chip still in its power-on reset may miss the first */

typedef struct {
    stm32_spi_dev_t *dev;
    int8_t rot[9];      /* body = rot * sensor */
    bool ok;
    uint8_t who;        /* the WHO_AM_I it answered */
} mpu6000_t;

/* Reset, identify (WHO_AM_I) and configure; HAL_ERR_NODEV if absent, HAL_ERR_IO if a
 * configuration write does not read back. */
int mpu6000_init(mpu6000_t *m, stm32_spi_dev_t *dev, const int8_t rot[9]);
/* One burst read of INT_STATUS, accel, temperature and gyro: HAL_ERR_NODATA when
 * DATA_RDY says no sample came since the last read (nothing is re-read as new),
 * else the sample scaled to SI and rotated into the body frame. */
int mpu6000_read(mpu6000_t *m, hal_imu_sample_t *s);

#endif
