pub use tracking;
