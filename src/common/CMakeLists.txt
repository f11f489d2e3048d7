# src/common: JSON reading (the only cJSON user), hashes and HMAC (nettle, zlib), atomic files,
# paths, what bhlsim may replace (out.c), plots (gnuplot), wire encoding
bhl_layer(common json.c csv.c util.c out.c hash.c plot.c bhl_assert.c)
target_link_libraries(bhl_common PRIVATE PkgConfig::CJSON PkgConfig::NETTLE PkgConfig::ZLIB)
