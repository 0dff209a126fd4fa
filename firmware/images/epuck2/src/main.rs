//! The PFSM controller on a real e-puck2 (STM32F407).
//!
//! Board set-up follows GCtronic's firmware: 24 MHz external clock in bypass mode, PLL to 168 MHz
//! (APB1 42 MHz, APB2 84 MHz); I2C1 on PB8/PB9 at 200 kHz after a 16-pulse SCL unlock, carrying the
//! ground-sensor module (0x60) and the range-and-bearing board (0x20); the infrared array on ADC1
//! paced by TIM2; the steppers on TIM3 (right) and TIM4 (left); trace frames out on USART3.
//! TIM5 paces the 10 Hz control loop.
//!
//! Log: defmt over RTT (`defmt-rtt`), read by the debug probe (`cargo run --release` runs
//! `probe-rs run`, see `.cargo/config.toml`): the boot banner with the machine's short hash, device
//! faults and recoveries, trace-queue overflows. Trace frames keep USART3; the two never mix.
//!
//! Build-time settings (environment variables read by `build.rs`, which fails the build on a bad
//! value; the image carries no parser):
//! - `PFSM_FSM`: the AutoMoDe configuration string to run (default: Results-Transferability,
//!   experiment 1, e-puck foraging, first machine), checked by the parser `pfsm fsm check` uses;
//! - `PFSM_ROBOT_ID`: the robot's id (default: folded from the MCU's 96-bit unique id);
//! - `PFSM_SEED`: the generator seed (default: derived from the robot id and `PFSM_RUN`);
//! - `PFSM_RUN`: the run number written into the trace header (default 0);
//! - `PFSM_STEPS`: control steps before the run ends (default 1200, two minutes).

#![no_std]
#![no_main]

mod i2c_bus;
mod infrared;
mod motors;
mod serial_trace;

use core::cell::RefCell;

use defmt_rtt as _;
use embedded_hal_bus::i2c::RefCellDevice;
use panic_halt as _;
use pfsm_firmware::drivers::ground::{self, GroundModule};
use pfsm_firmware::drivers::rab::{RangeAndBearing, RangeCalibration, DEFAULT_TX_POWER};
use pfsm_firmware::drivers::stepper::{SharedWheels, Side, Stepper};
use pfsm_firmware::hal::{InfraredCalibration, Wheels};
use pfsm_firmware::{Controller, Entry, Logger, Robot, TraceQueue};
use pfsm_shared::trace::TraceWriter;
use stm32f4xx_hal::adc::config::{AdcConfig, Clock};
use stm32f4xx_hal::adc::Adc;
use stm32f4xx_hal::pac::{self, Interrupt, NVIC};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::serial::{Config, Serial};

use crate::infrared::{BoardInfrared, Channels};
use crate::serial_trace::SerialTrace;

/// What `build.rs` compiled in: `MACHINE` and `MACHINE_HASH`, and the numeric settings.
mod settings {
    include!(concat!(env!("OUT_DIR"), "/settings.rs"));
}

/// Bytes of trace queue between the control loop and the USART ring.
const QUEUE_BYTES: usize = 4096;

static QUEUE: TraceQueue<QUEUE_BYTES> = TraceQueue::new();

/// Address of the STM32F4's 96-bit unique device id.
const UID_ADDRESS: usize = 0x1FFF_7A10;

#[cortex_m_rt::entry]
fn main() -> ! {
    let Some(dp) = pac::Peripherals::take() else {
        halt()
    };

    let rcc = dp.RCC.constrain();
    let clocks = rcc
        .cfgr
        .use_hse(24.MHz())
        .bypass_hse_oscillator()
        .sysclk(168.MHz())
        .hclk(168.MHz())
        .pclk1(42.MHz())
        .pclk2(84.MHz())
        .freeze();

    let gpiob = dp.GPIOB.split();
    let gpioc = dp.GPIOC.split();
    let gpiod = dp.GPIOD.split();
    let gpioe = dp.GPIOE.split();

    let robot_id = settings::ROBOT_ID.unwrap_or_else(unique_robot_id);
    let run = settings::RUN.unwrap_or(0);
    let seed = settings::SEED
        .unwrap_or(((robot_id as u64) << 32) ^ run as u64 ^ 0x5eed_0000_0000_0000);
    let steps = settings::STEPS.unwrap_or(1200);
    defmt::info!(
        "pfsm-epuck2 boot: machine {=u32:08x} ({=usize} states), robot {=u16}, run {=u32}, seed {=u64}, {=u32} steps",
        settings::MACHINE_HASH,
        settings::MACHINE.len(),
        robot_id,
        run,
        seed,
        steps
    );

    let Ok(tx) = Serial::tx(
        dp.USART3,
        gpiod.pd8,
        Config::default().baudrate(serial_trace::BAUD.bps()),
        &clocks,
    ) else {
        defmt::error!("USART3 set-up failed: no trace link");
        halt()
    };
    let mut trace = SerialTrace::install(tx);
    // SAFETY: the USART3 handler only touches state installed above.
    unsafe { NVIC::unmask(Interrupt::USART3) };

    // Steppers: coils IN1..IN4 = PE9, PE8, PE11, PE10 (left), PE13, PE12, PE14, PE15 (right).
    let left_coils = [
        gpioe.pe9.into_push_pull_output().erase(),
        gpioe.pe8.into_push_pull_output().erase(),
        gpioe.pe11.into_push_pull_output().erase(),
        gpioe.pe10.into_push_pull_output().erase(),
    ];
    let right_coils = [
        gpioe.pe13.into_push_pull_output().erase(),
        gpioe.pe12.into_push_pull_output().erase(),
        gpioe.pe14.into_push_pull_output().erase(),
        gpioe.pe15.into_push_pull_output().erase(),
    ];
    let Ok(left) = Stepper::new(left_coils, Side::Left);
    let Ok(right) = Stepper::new(right_coils, Side::Right);
    motors::start(
        left,
        right,
        dp.TIM4.counter_us(&clocks),
        dp.TIM3.counter_us(&clocks),
    );

    // Infrared array.
    let adc = Adc::adc1(
        dp.ADC1,
        true,
        AdcConfig::default().clock(Clock::Pclk2_div_8),
    );
    let channels = Channels {
        ir0: gpioc.pc2.into_analog(),
        ir1: gpioc.pc3.into_analog(),
        ir2: gpioc.pc4.into_analog(),
        ir3: gpioc.pc5.into_analog(),
        ir4: gpiob.pb1.into_analog(),
        ir5: gpiob.pb0.into_analog(),
        ir6: gpioc.pc0.into_analog(),
        ir7: gpioc.pc1.into_analog(),
    };
    let emitters = [
        gpiob.pb12.into_push_pull_output().erase(),
        gpiob.pb14.into_push_pull_output().erase(),
        gpioe.pe2.into_push_pull_output().erase(),
        gpioe.pe3.into_push_pull_output().erase(),
    ];
    let infrared = BoardInfrared::start(
        adc,
        channels,
        emitters,
        dp.TIM2.counter_us(&clocks),
        InfraredCalibration::DEFAULT,
    );

    // SAFETY: each handler only touches the state its module installed above.
    unsafe {
        NVIC::unmask(Interrupt::TIM2);
        NVIC::unmask(Interrupt::TIM3);
        NVIC::unmask(Interrupt::TIM4);
    }

    // I2C extension boards, sharing one bus.
    let bus = RefCell::new(i2c_bus::start(dp.I2C1, gpiob.pb8, gpiob.pb9, &clocks));
    let ground = GroundModule::new(RefCellDevice::new(&bus), ground::Calibration::default());
    let mut rab = RangeAndBearing::new(RefCellDevice::new(&bus), RangeCalibration::default());
    // A board that fails here shows up as a range-and-bearing fault on the first step.
    if rab.init(DEFAULT_TX_POWER).is_err() {
        defmt::warn!("range-and-bearing board: no answer at start-up");
    }

    let mut robot = Robot {
        infrared,
        ground,
        rab,
        wheels: SharedWheels::new(&motors::LEFT, &motors::RIGHT),
    };
    let mut controller = Controller::new(settings::MACHINE, robot_id, seed);
    let Ok(writer) = TraceWriter::new(robot_id) else {
        defmt::error!("robot id {=u16} cannot be written in a trace", robot_id);
        halt()
    };
    let mut logger = Logger::new(&QUEUE, writer);

    let mut period = dp.TIM5.counter_us(&clocks);
    // 100 ms fits TIM5's 32-bit counter at 1 MHz.
    let _ = period.start(100.millis());
    // The first period also lets the infrared array complete its first cycles.
    let _ = nb::block!(period.wait());

    let header = controller.header(run);
    let _ = logger.log(0, Entry::Header(&header));
    QUEUE.transmit(&mut trace);
    for _ in 0..steps {
        // Drops and encode errors are accounted in the trace itself (Overflow records).
        let _ = controller.step(&mut robot, &mut logger);
        QUEUE.transmit(&mut trace);
        let _ = nb::block!(period.wait());
    }
    let Ok(()) = robot.wheels.stop();
    let end = controller.end();
    let _ = logger.log(steps, Entry::End(&end));
    defmt::info!(
        "run done: {=u32} steps, {=u32} trace frames dropped",
        steps,
        logger.dropped_total()
    );
    loop {
        QUEUE.transmit(&mut trace);
        if QUEUE.is_empty() {
            cortex_m::asm::wfi();
        }
    }
}

/// The robot id folded from the MCU's unique id, so robots flashed with one image differ.
fn unique_robot_id() -> u16 {
    // SAFETY: the unique id is three read-only words in system memory.
    let words: [u32; 3] = core::array::from_fn(|i| unsafe {
        core::ptr::read_volatile((UID_ADDRESS as *const u32).add(i))
    });
    let folded = words[0] ^ words[1] ^ words[2];
    (folded ^ (folded >> 16)) as u16
}

/// Stops with the motors released (their timers never started, or the caller stopped them).
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
