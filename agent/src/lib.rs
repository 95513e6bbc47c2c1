//! The decisions of afford: candidate pixels, acquisition strategies and the exploration loop.
