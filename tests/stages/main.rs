//! Stage tests on small scenes (tens of staples, seconds each).

mod bed;
mod hooking;
mod hostile;
mod pluviation;
mod pull;
mod toy;
mod unconfined;
mod vibration;
