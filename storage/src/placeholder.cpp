namespace palp::storage { int storage_placeholder_ = 0; }
