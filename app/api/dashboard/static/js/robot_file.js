// A robot file read in the browser, as `hexarot-tune submit --robot FILE` reads it: the robot's
// fields (examples/robot-heavy.toml lists them) at the top level or under [robot], in JSON or in
// TOML. The TOML read here is what robot files hold: `name = value` lines, numbers and arrays of
// numbers (nested, spanning lines), comments and the [robot] header. The service checks the fields
// themselves (an unknown name, a shape, a range) and names the one at fault.

/** Strip a comment from a TOML line (robot files hold no strings, so `#` always starts one). */
const uncommented = (line) => line.replace(/#.*$/, "").trim();

/**
 * A JSON.parse reviver that keeps a float written with a point or an exponent (200.0, 2e3) a float
 * when the spec is sent again: JSON.rawJSON of its own text, since JSON.stringify writes 200.0 as
 * 200, an integer, which the service keeps as such in the robot's overrides (so the job's spec and
 * hash would differ from `hexarot-tune submit --robot FILE`'s, whose TOML and JSON readers keep it
 * a float). Where the browser has no JSON.rawJSON, the number stays as JSON.parse reads it.
 */
function keepFloats(key, value, context) {
  if (typeof value !== "number" || !Number.isInteger(value) || !context?.source || !JSON.rawJSON) return value;
  return /[.eE]/.test(context.source) ? JSON.rawJSON(context.source) : value;
}

const balance = (text) => [...text].reduce((depth, c) => depth + (c === "[" ? 1 : c === "]" ? -1 : 0), 0);

function tomlNumbers(text, name, line) {
  // TOML's numbers as JSON reads them: no underscores, no leading +, no trailing comma in an array
  const json = text.replace(/(\d)_(?=\d)/g, "$1").replace(/(^|[[,\s])\+/g, "$1").replace(/,\s*]/g, "]");
  if (/\b(inf|nan)\b/.test(json)) throw new Error(`${name} (line ${line}) must be finite, got ${text}`);
  try {
    return JSON.parse(json, keepFloats);
  } catch {
    throw new Error(`${name} (line ${line}): not a number or an array of numbers: ${text}`);
  }
}

function parseToml(text) {
  const fields = {};
  let table = "";
  let pending = null; // [name, text so far, line] of a value whose brackets are still open
  text.split(/\r\n|\r|\n/).forEach((raw, index) => {
    const line = uncommented(raw);
    if (pending) {
      pending[1] += ` ${line}`;
      if (balance(pending[1]) <= 0) {
        fields[pending[0]] = tomlNumbers(pending[1], pending[0], pending[2]);
        pending = null;
      }
      return;
    }
    if (!line) return;
    const header = line.match(/^\[\s*([A-Za-z0-9_.-]+)\s*\]$/);
    if (header) {
      table = header[1];
      if (table !== "robot") throw new Error(`line ${index + 1}: [${table}]: a robot file has its fields at the top or under [robot]`);
      return;
    }
    const pair = line.match(/^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.+)$/);
    if (!pair) throw new Error(`line ${index + 1} is not \`name = value\`: ${raw.trim()}`);
    const [, name, value] = pair;
    if (balance(value) > 0) pending = [name, value, index + 1];
    else fields[name] = tomlNumbers(value, name, index + 1);
  });
  if (pending) throw new Error(`${pending[0]} (line ${pending[2]}): an array that is never closed`);
  return fields;
}

/** The robot fields of a robot file named `name` with content `text`; throws an Error that says what is wrong. */
export function parseRobotFile(name, text) {
  let document;
  if (/\.json$/i.test(name)) {
    try {
      document = JSON.parse(text, keepFloats);
    } catch (error) {
      throw new Error(`not JSON: ${error.message}`);
    }
  } else document = parseToml(text);
  const fields = document && typeof document === "object" && !Array.isArray(document) ? document.robot ?? document : null;
  if (!fields || typeof fields !== "object" || Array.isArray(fields)) throw new Error("must hold a table of the robot's fields");
  if (!Object.keys(fields).length) throw new Error("holds no field (e.g. tau_max = 1500.0, at the top or under [robot])");
  return fields;
}

/** The robot fields of the file chosen in the file input `input`, or null when none is chosen. */
export async function chosenRobot(input) {
  const file = input.files?.[0];
  if (!file) return null;
  return parseRobotFile(file.name, await file.text());
}
