// Validate GeoJSON files with @placemarkio/check-geojson (RFC 7946: types, closed rings of four
// or more positions, winding). Usage: node check_geojson.cjs MODULE_DIR FILE...
// Prints "valid FILE" or "invalid FILE: issues" per file; exits 1 if any is invalid.
const { check } = require(process.argv[2]);
const fs = require("fs");
let bad = 0;
for (const file of process.argv.slice(3)) {
  try {
    check(fs.readFileSync(file, "utf8"));
    console.log("valid " + file);
  } catch (e) {
    bad += 1;
    console.log("invalid " + file + ": " + JSON.stringify(e.issues || e.message));
  }
}
process.exit(bad ? 1 : 0);
