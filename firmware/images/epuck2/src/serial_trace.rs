//! Trace frames out over USART3 (PD8 TX), the link GCtronic's firmware runs at 115200 baud to the
//! ESP32 radio module, which relays it over Bluetooth.
//!
//! The frames keep this link whether or not a debug probe is attached: the defmt log goes over RTT
//! (a RAM ring the probe reads over SWD), and semihosting would halt the CPU without a debugger.
//! Frames are copied into a byte ring and drained by the USART3 interrupt, so the control loop never
//! waits for the line.

use core::cell::RefCell;

use critical_section::Mutex;
use embedded_hal_nb::serial::Write as _;
use heapless::Deque;
use pfsm_firmware::hal::TraceSink;
use stm32f4xx_hal::pac::{interrupt, USART3};
use stm32f4xx_hal::serial::{Tx, TxISR, TxListen};

/// Baud rate of GCtronic's USART3 link to the radio module.
pub const BAUD: u32 = 115_200;

/// Bytes the ring holds: about 0.35 s of line time at 115200 baud.
const RING_BYTES: usize = 4096;

static TX: Mutex<RefCell<Option<Tx<USART3>>>> = Mutex::new(RefCell::new(None));
static RING: Mutex<RefCell<Deque<u8, RING_BYTES>>> = Mutex::new(RefCell::new(Deque::new()));

/// The sink the logger transmits through; owns nothing, the port lives in [`TX`].
pub struct SerialTrace;

impl SerialTrace {
    /// Installs the transmitter; call before unmasking the USART3 interrupt.
    pub fn install(tx: Tx<USART3>) -> SerialTrace {
        critical_section::with(|cs| TX.borrow_ref_mut(cs).replace(tx));
        SerialTrace
    }
}

impl TraceSink for SerialTrace {
    /// Takes the whole frame if the ring has room for it, else none of it.
    fn send(&mut self, frame: &[u8]) -> bool {
        critical_section::with(|cs| {
            let mut ring = RING.borrow_ref_mut(cs);
            if ring.capacity() - ring.len() < frame.len() {
                return false;
            }
            for &byte in frame {
                // Cannot fail: room was checked above.
                let _ = ring.push_back(byte);
            }
            if let Some(tx) = TX.borrow_ref_mut(cs).as_mut() {
                tx.listen();
            }
            true
        })
    }
}

#[interrupt]
fn USART3() {
    critical_section::with(|cs| {
        let mut ring = RING.borrow_ref_mut(cs);
        let mut tx = TX.borrow_ref_mut(cs);
        let Some(tx) = tx.as_mut() else { return };
        while tx.is_tx_empty() {
            match ring.pop_front() {
                Some(byte) => {
                    // The data register is empty, so the write cannot block or fail.
                    let _ = tx.write(byte);
                }
                None => {
                    tx.unlisten();
                    break;
                }
            }
        }
    });
}
