/* redis_scripts.c - the Lua scripts the server sends to Redis (EVAL).
 * See redis_scripts.h. */
#include "redis_scripts.h"

/* Admission, atomic: the client's unfinished jobs (forgetting ended ones)
 * against its cap, then the kept jobs (forgetting expired ones, then the
 * finished one that ended first) against max_kept; then the record, the
 * job's points stream with its consumer group, and its place in the active
 * set.  KEYS: jobs zset, client set, job hash, points stream.  ARGV: id,
 * max_kept, max_per_client, created, expire_s, field/value pairs...
 * Returns 0, -1 (client cap) or -2 (kept jobs all unfinished). */
const char ADMIT_LUA[] =
    "local P='" RK_PREFIX "'\n"
    "local function st(id) return redis.call('HGET',P..'job:'..id,'status') end\n"
    "local n=0\n"
    "for _,id in ipairs(redis.call('SMEMBERS',KEYS[2])) do\n"
    "  if st(id)=='queued' then n=n+1 else redis.call('SREM',KEYS[2],id) end end\n"
    "if tonumber(ARGV[3])>0 and n>=tonumber(ARGV[3]) then return -1 end\n"
    "local max=tonumber(ARGV[2])\n"
    "if redis.call('ZCARD',KEYS[1])>=max then\n"
    "  local victim,vt=nil,nil\n"
    "  for _,id in ipairs(redis.call('ZRANGE',KEYS[1],0,-1)) do\n"
    "    local h=redis.call('HMGET',P..'job:'..id,'status','finished')\n"
    "    if not h[1] then redis.call('ZREM',KEYS[1],id)\n"
    "    elseif h[1]~='queued' then local f=tonumber(h[2]) or 0\n"
    "      if not vt or f<vt then victim,vt=id,f end end end\n"
    "  if redis.call('ZCARD',KEYS[1])>=max then\n"
    "    if not victim then return -2 end\n"
    "    redis.call('DEL',P..'job:'..victim,P..'cells:'..victim,P..'seen:'..victim,P..'points:'..victim)\n"
    "    redis.call('ZREM',KEYS[1],victim) end end\n"
    "redis.call('XGROUP','CREATE',KEYS[4],'" RK_GROUP "','0','MKSTREAM')\n" /* the first of the record's writes */
    "redis.call('HSET',KEYS[3],unpack(ARGV,6))\n"
    "redis.call('ZADD',KEYS[1],ARGV[4],ARGV[1])\n"
    "redis.call('SADD',KEYS[2],ARGV[1])\n"
    "redis.call('SADD','" RK_ACTIVE "',ARGV[1])\n"
    "for i=2,4 do redis.call('EXPIRE',KEYS[i],ARGV[5]) end\n"
    "return 0\n";

/* Ends a queued job; its points not yet computed go with its stream.
 * KEYS: hash, cells, seen, points stream.  ARGV: id, status, ttl_s,
 * finished, field/value pairs...  Returns 1 if ended now, else 0. */
const char END_LUA[] =
    "if redis.call('HGET',KEYS[1],'status')~='queued' then return 0 end\n"
    "local c=redis.call('HGET',KEYS[1],'client')\n"
    "redis.call('HSET',KEYS[1],'status',ARGV[2],'finished',ARGV[4])\n"
    "if #ARGV>4 then redis.call('HSET',KEYS[1],unpack(ARGV,5)) end\n"
    "for i=1,3 do redis.call('EXPIRE',KEYS[i],ARGV[3]) end\n"
    "redis.call('DEL',KEYS[4])\n"
    "redis.call('SREM','" RK_ACTIVE "',ARGV[1])\n"
    "redis.call('SREM','" RK_PREFIX "client:'..c,ARGV[1])\n"
    "return 1\n";

/* DELETE of a job that has ended: forget it.  KEYS: hash, cells, seen,
 * points stream (gone already, unless the record was odd), jobs zset.
 * ARGV: id.  Returns 1 if it existed and had ended, 0 if it is
 * queued (the caller ends it with END_LUA), -1 if unknown. */
const char FORGET_LUA[] =
    "local s=redis.call('HGET',KEYS[1],'status')\n"
    "if not s then return -1 end\n"
    "if s=='queued' then return 0 end\n"
    "redis.call('DEL',KEYS[1],KEYS[2],KEYS[3],KEYS[4])\n"
    "redis.call('ZREM',KEYS[5],ARGV[1])\n"
    "return 1\n";

/* The cells of n points (as many as write_cells sends), each acknowledged
 * in the same step, after its writes (Redis does not undo a script that
 * fails midway: a point whose write failed stays pending, so it is
 * written again, never lost); a job's last point also drops its stream.
 * Then, in the same round trip, up to ARGV[1] new entries of the stream
 * KEYS[1] for consumer ARGV[2], as XREADGROUP gives them (pcall: a missing
 * group comes back as an error, not thrown).  KEYS: the stream to read,
 * then per point its hash, cells, seen, stream.  ARGV: count, consumer,
 * ttl_s, now, then per point offset, bytes, k, id, entry.  Returns one code
 * per point, -1 (job not queued: nothing written), 0 (written before), 1
 * (counted), 2 (the job's last point: it is done), and the entries read,
 * if any. */
const char CELLS_LUA[] =
    "local function ack(st,entry)\n"
    "  redis.call('XACK',st,'" RK_GROUP "',entry)\n"
    "  redis.call('XDEL',st,entry)\n"
    "end\n"
    "local function cell(h,cs,sn,st,off,bytes,k,id,entry)\n"
    "  if redis.call('HGET',h,'status')~='queued' then ack(st,entry) return -1 end\n"
    "  redis.call('SETRANGE',cs,off,bytes)\n"
    "  if redis.call('SETBIT',sn,k,1)==1 then ack(st,entry) return 0 end\n"
    "  local more=redis.call('HINCRBY',h,'done',1)<tonumber(redis.call('HGET',h,'points'))\n"
    "  ack(st,entry)\n"
    "  if more then return 1 end\n"
    "  local c=redis.call('HGET',h,'client')\n"
    "  redis.call('HSET',h,'status','done','finished',ARGV[4])\n"
    "  for _,key in ipairs({h,cs,sn}) do redis.call('EXPIRE',key,ARGV[3]) end\n"
    "  redis.call('DEL',st)\n"
    "  redis.call('SREM','" RK_ACTIVE "',id)\n"
    "  redis.call('SREM','" RK_PREFIX "client:'..c,id)\n"
    "  return 2\n"
    "end\n"
    "local out={}\n"
    "for i=1,(#KEYS-1)/4 do\n"
    "  local K,A=1+4*(i-1),4+5*(i-1)\n"
    "  out[i]=cell(KEYS[K+1],KEYS[K+2],KEYS[K+3],KEYS[K+4],ARGV[A+1],ARGV[A+2],ARGV[A+3],ARGV[A+4],ARGV[A+5])\n"
    "end\n"
    "if tonumber(ARGV[1])>0 then\n"
    "  out[#out+1]=redis.pcall('XREADGROUP','GROUP','" RK_GROUP "',ARGV[2],'COUNT',ARGV[1],'STREAMS',KEYS[1],'>')\n"
    "end\n"
    "return out\n";

const char ACK_LUA[] = "redis.call('XACK',KEYS[1],'" RK_GROUP "',ARGV[1])\n"
                       "return redis.call('XDEL',KEYS[1],ARGV[1])\n";

/* The queued jobs: { ids whose stream is there, sorted; ids whose stream is
 * gone (Redis lost it) }.  Drops ended and unknown jobs from the set.
 * KEYS: the active set. */
const char ACTIVE_LUA[] =
    "local ok,lost={},{}\n"
    "for _,id in ipairs(redis.call('SMEMBERS',KEYS[1])) do\n"
    "  if redis.call('HGET','" RK_PREFIX "job:'..id,'status')~='queued' then redis.call('SREM',KEYS[1],id)\n"
    "  elseif redis.call('EXISTS','" RK_PREFIX "points:'..id)==1 then ok[#ok+1]=id\n"
    "  else lost[#lost+1]=id end end\n"
    "table.sort(ok)\n"
    "return {ok,lost}\n";
