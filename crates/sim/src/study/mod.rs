//! Design studies (issue 7): sweeps, the result cache, shards, design comparison.
