#!/usr/bin/env python3
"""Lists C++ functions longer than a bound: `function_lengths.py BOUND FILE...` prints
`file:line: name (N lines)` for each function body of more than BOUND lines.

A brace-depth counter, not a parser: comments, string and character literals are blanked first;
a '{' opens a function body when the text before it (since the last ';', '{' or '}') holds a ')'
and no namespace/class/struct/enum/union keyword or '=', and no function is open yet. Lambdas and
local classes count towards the function around them."""
import re
import sys

SCOPE = re.compile(r'\b(namespace|class|struct|union|enum)\b|extern\s+"C"|=\s*$|=\s*\[')


def blank(src):
    """Comments and literals replaced by spaces (newlines kept, so line numbers hold)."""
    out, i, n = [], 0, len(src)
    while i < n:
        c = src[i]
        if src.startswith('//', i):
            j = src.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif src.startswith('/*', i):
            j = src.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', src[i:j]))
            i = j
        elif src.startswith('R"', i) and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == '_')):
            m = re.match(r'R"([^(\s]*)\(', src[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = ')' + m.group(1) + '"'
            j = src.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + re.sub(r'[^\n]', ' ', src[i + 2:j]))
            i = j
        elif c in '"\'' and not (c == "'" and i > 0 and src[i - 1].isalnum()):  # 1'000 digit separators
            j = i + 1
            while j < n and src[j] != c and src[j] != '\n':
                j += 2 if src[j] == '\\' else 1
            out.append(c + ' ' * (min(j, n) - i - 1) + (c if j < n else ''))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(path):
    text = blank(open(path, encoding='utf-8', errors='replace').read())
    line, depth, header = 1, 0, ''
    fn = None  # (depth at which it opened, first line, name)
    for c in text:
        if c == '\n':
            line += 1
        if c == '{':
            h = re.sub(r'\btemplate\s*<[^{]*?>', '', header).strip()
            if fn is None and ')' in h and not SCOPE.search(h):
                names = re.findall(r'([A-Za-z_~][A-Za-z0-9_:~]*(?:operator\S*?)?)\s*\(', h)
                fn = (depth, line, names[0] if names else '?')
            depth += 1
            header = ''
        elif c == '}':
            depth -= 1
            header = ''
            if fn is not None and depth == fn[0]:
                yield fn[2], fn[1], line - fn[1] + 1
                fn = None
        elif c == ';':
            header = ''
        else:
            header += c
            if c == '#':  # a preprocessor line is not a header
                header = ''


def main():
    bound = int(sys.argv[1])
    for path in sys.argv[2:]:
        for name, first, length in functions(path):
            if length > bound:
                print(f'{path}:{first}: {name} ({length} lines)')


if __name__ == '__main__':
    main()
